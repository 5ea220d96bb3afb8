// aquatof snapshot MESH.ply --out IMG.png: a picture of a (heatmap) mesh, rendered with Embree.
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "aquatof/core/error.h"
#include "aquatof/score/coloured_ply.h"
#include "aquatof/sim/snapshot.h"
#include "command.h"

namespace aquatof::cli {
namespace {

class SnapshotCommand : public Command {
 public:
  CLI::App* Add(CLI::App& app, int* threads) override {
    CLI::App* sub = app.add_subcommand(
        "snapshot", "render a PLY mesh with its vertex colours (a score heatmap) to a PNG");
    sub->add_option("mesh", mesh_, "PLY mesh or point cloud (colours: vertex red, green, blue)")
        ->required();
    sub->add_option("--out", out_, "output PNG")->required();
    sub->add_option("--width", options_.width, "image width, pixels")->capture_default_str();
    sub->add_option("--height", options_.height, "image height, pixels")->capture_default_str();
    sub->add_option("--view", view_,
                    "front (along +z) | top (along +y) | iso (along (-1,1,1)) | DX,DY,DZ: the "
                    "direction the camera looks along")
        ->capture_default_str();
    sub->add_option("--fov", options_.vertical_fov_deg, "vertical field of view, degrees")
        ->capture_default_str();
    sub->add_option("--supersampling", options_.supersampling, "n x n samples per pixel")
        ->capture_default_str();
    sub->add_option("--point-radius", options_.point_radius_m,
                    "sphere radius of point-cloud points, metres (0: 1/400 of the diagonal)")
        ->capture_default_str();
    AddThreadsOption(sub, threads);
    sub->add_flag("--force", force_, "replace an existing image");
    return sub;
  }

  int Run() override {
    options_.view_direction = ViewDirectionFromName(view_);
    options_.Check();
    // Refuse an existing image before the work (WritePngRgb8 checks again when it writes).
    std::error_code ec;
    if (!force_ && std::filesystem::exists(std::filesystem::symlink_status(out_, ec))) {
      throw InputError(out_, 0, "", "already exists; use --force to overwrite");
    }
    const ColouredMesh mesh = ReadColouredPly(mesh_);
    const RgbImage image = RenderSnapshot(mesh.mesh, mesh.colours, options_);
    WritePngRgb8(out_, image, force_);
    std::printf("aquatof snapshot: %s (%zu vertices, %zu triangles%s), view %s -> %s (%d x %d)\n",
                mesh_.c_str(), mesh.mesh.vertices.size(), mesh.mesh.triangles.size(),
                mesh.colours.empty() ? ", no colours" : "", view_.c_str(), out_.c_str(),
                image.width, image.height);
    return kExitOk;
  }

 private:
  SnapshotOptions options_;
  std::string mesh_, out_, view_ = "front";
  bool force_ = false;
};

}  // namespace
}  // namespace aquatof::cli

AQUATOF_REGISTER_COMMAND(35, aquatof::cli::SnapshotCommand)
