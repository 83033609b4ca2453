// atlas: the ShapeAtlas command-line program (see docs/cli.md).
#include <iostream>
#include <map>

#include "atlas/core/error.h"
#include "atlas/core/process.h"
#include "atlas/core/version.h"
#include "commands.h"

int main(int argc, char** argv) {
  atlas::init_process(argv);
  CLI::App app{"ShapeAtlas: elastic shape analysis of genus-0 surfaces"};
  app.set_version_flag("--version", std::string("atlas ") + atlas::kVersion);
  app.require_subcommand(1);
  std::map<CLI::App*, atlas::app::Runner> runners;
  auto add = [&](auto fn) {
    auto run = fn(app);
    const auto after = app.get_subcommands([](const CLI::App*) { return true; });
    runners[after.back()] = std::move(run);
  };
  add(atlas::app::add_validate);
  add(atlas::app::add_synth);
  add(atlas::app::add_param);
  add(atlas::app::add_init);
  add(atlas::app::add_add);
  add(atlas::app::add_info);
  add(atlas::app::add_export);
  add(atlas::app::add_register);
  add(atlas::app::add_geodesic);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const atlas::Error& e) {
    std::cerr << "atlas: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "atlas: internal error: " << e.what() << '\n';
    return 3;
  }
  return 2;
}
