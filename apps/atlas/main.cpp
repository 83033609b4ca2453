// atlas: the ShapeAtlas command-line program (see docs/cli.md).
#include <iostream>
#include <map>
#include <new>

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
  add(atlas::app::add_check);
  add(atlas::app::add_compact);
  add(atlas::app::add_run);
  add(atlas::app::add_export);
  add(atlas::app::add_register);
  add(atlas::app::add_geodesic);
  add(atlas::app::add_distances);
  add(atlas::app::add_classify);
  add(atlas::app::add_query);
  add(atlas::app::add_mean);
  add(atlas::app::add_pca);
  add(atlas::app::add_sample);
  add(atlas::app::add_symmetry);
  add(atlas::app::add_landmarks);
  // an unknown command gets its own message (CLI11 would say "A subcommand is required")
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "atlas: error: unknown command '" << argv[1] << "' (commands: " << names << "; see atlas --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // every usage error exits with 2 (docs/cli.md), whatever CLI11's own code for it
    std::string cmd = "atlas";
    // the deepest parsed command (atlas landmarks detect ...), not just the first level
    for (const CLI::App* at = &app;;) {
      const auto subs = at->get_subcommands();
      if (subs.empty()) break;
      at = subs.front();
      cmd += " " + at->get_name();
    }
    std::cerr << "atlas: error: " << e.what() << "\n" << "Run '" << cmd << " --help' for the options.\n";
    return 2;
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const atlas::app::UsageError& e) {
    std::cerr << "atlas: error: " << e.what() << '\n';
    return 2;
  } catch (const atlas::Error& e) {
    std::cerr << "atlas: error: " << e.what() << '\n';
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "atlas: error: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "atlas: internal error: " << e.what() << '\n';
    return 3;
  }
  return 2;
}
