// sphdisc paper --out DIR INVISCID VISCOUS: Lanzafame (2003) Figs. 1-9 for its
// two models side by side, from each model's result directory (the files of
// sphdisc structure and observe, and the run's diagnostics; docs/paper.md).
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/observe/paper_figures.hpp"

namespace {

struct Options {
  std::string inviscid, viscous, out;
  bool overwrite = false;
};

int run(const Options& o) {
  auto claim = sphdisc::OutputClaim::folder(o.out, {"paper", o.inviscid, sphdisc::new_or_overwrite(o.overwrite)});
  const auto files = sphdisc::observe::write_paper_figures(o.out, o.inviscid, o.viscous);
  claim.finish();
  for (const auto& f : files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"paper", "The paper's Figs. 1-9 for its inviscid and viscous models, from their result directories",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("inviscid", o->inviscid,
                      "the inviscid model's result directory (structure/, observe/, diagnostics.csv)")
           ->required();
       sub.add_option("viscous", o->viscous, "the viscous model's result directory")->required();
       sub.add_option("--out", o->out, "output directory for the PNGs")->required();
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       return [o] { return run(*o); };
     }}};
}  // namespace
