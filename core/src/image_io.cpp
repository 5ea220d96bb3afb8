// image_io
