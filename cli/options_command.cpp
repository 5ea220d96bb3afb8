// aquatof options JOB [--markdown]: a job's --set keys as its registry declares them.
#include <cstdio>

#include "aquatof/core/error.h"
#include "aquatof/recon/pipelines.h"
#include "aquatof/recon/reconstruct_options.h"
#include "command.h"

namespace aquatof::cli {
namespace {

class OptionsCommand : public Command {
 public:
  CLI::App* Add(CLI::App& app, int* /*threads*/) override {
    CLI::App* sub = app.add_subcommand(
        "options", "list a job's --set keys: default, allowed values, unit, meaning");
    sub->add_option("job", job_, "reconstruct")->required();
    sub->add_flag("--markdown", markdown_,
                  "print the table of the job's README (recon/README.md for reconstruct)");
    return sub;
  }
  int Run() override {
    if (job_ != "reconstruct")
      throw InputError("job", 0, "", "unknown job '" + job_ + "' (expected reconstruct)");
    ReconstructOptions o;
    OptionRegistry registry("reconstruct");
    RegisterReconstructOptions(registry, &o);
    std::fputs((markdown_ ? registry.MarkdownTable() : registry.HelpText()).c_str(), stdout);
    return kExitOk;
  }

 private:
  std::string job_;
  bool markdown_ = false;
};

}  // namespace
}  // namespace aquatof::cli

AQUATOF_REGISTER_COMMAND(80, aquatof::cli::OptionsCommand)
