# aquatof_calibration: calibration of the camera in its housing (issue 5). So far: the thesis's
# pinhole + Brown-Conrady calibration (OpenCV) from board corners.
file(GLOB AQUATOF_CALIBRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(aquatof_calibration ${AQUATOF_CALIBRATION_SOURCES})
target_include_directories(aquatof_calibration PUBLIC include)
target_link_libraries(aquatof_calibration PUBLIC aquatof_core PRIVATE opencv_core opencv_calib3d)
aquatof_target_warnings(aquatof_calibration)
