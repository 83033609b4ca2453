#pragma once
// Subcommand registration for the atlas program. Each subcommand parses its options, calls the
// library and maps exceptions to an exit status; no algorithms live here.
#include <CLI/CLI.hpp>
#include <functional>

namespace atlas::app {

// A subcommand's run function returns the process exit status.
using Runner = std::function<int()>;

Runner add_validate(CLI::App& app);
Runner add_synth(CLI::App& app);
Runner add_init(CLI::App& app);
Runner add_add(CLI::App& app);
Runner add_info(CLI::App& app);
Runner add_export(CLI::App& app);
Runner add_register(CLI::App& app);
Runner add_geodesic(CLI::App& app);
Runner add_param(CLI::App& app);

}  // namespace atlas::app
