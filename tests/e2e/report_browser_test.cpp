// The study report in a real browser: a reduced study (2 classes x 3 synthetic creatures, a
// coarse grid) is run by `atlas run`, then headless Chromium opens index.html and every
// interactive page from file:// (no server; Chromium gets no network from file pages), waits for
// the first frame, and the test checks the page's own status (a WebGL context, at least one frame
// drawn, no error caught: window errors, failed loads and console.error all count), that the
// browser logged no console error, and that the screenshot is not blank. Skipped, visibly, when
// no Chromium is installed (scripts/test.sh installs Debian's chromium when it can).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

#include "atlas/core/file_util.h"
#include "creature_files.h"
#include "headless_browser.h"
#include "subprocess.h"
#include "test_support.h"

using namespace atlas;
namespace fs = std::filesystem;


TEST_CASE("report pages in headless chromium", "[e2e][browser][slow]") {
  const std::string chromium = test::find_chromium();
  if (chromium.empty()) {
    WARN("SKIPPED: no Chromium found (install Debian's chromium or set ATLAS_CHROMIUM)");
    return;
  }
  const std::string dir = test::output_dir("report_browser");
  for (const char* cls : {"straight", "bent"}) fs::create_directories(dir + "/" + cls);
  for (int i = 0; i < 3; ++i) {
    synth::CreatureOptions a, b;
    a.leg_length = b.leg_length = 0.9 + 0.08 * i;
    b.leg_bend_deg = {55.0, 55.0, -40.0, -40.0};
    test::write_creature_files(dir + "/straight", "c" + std::to_string(i), a, 2, "");
    test::write_creature_files(dir + "/bent", "c" + std::to_string(i), b, 2, "");
  }
  std::ofstream(dir + "/study.yaml") << "atlas: study.h5\n"
                                        "grid: [18, 36]\n"
                                        "shapes:\n"
                                        "  - {glob: \"straight/c*.off\", landmarks: \"straight/{stem}.txt\", label: straight}\n"
                                        "  - {glob: \"bent/c*.off\", landmarks: \"bent/{stem}.txt\", label: bent}\n"
                                        "mean: {per_class: true, max_iterations: 1}\n"
                                        "pca: {modes: 2}\n"
                                        "report: {dir: report, frame: 64, modes: 1}\n";
  const auto run = test::run_atlas_cli({"run", dir + "/study.yaml", "--quiet"}, {600, 0, {}});
  INFO(run.output);
  REQUIRE(run.status == 0);

  // the pages index.html links to, and index.html itself
  const std::string index = dir + "/report/index.html";
  const std::string html = read_file(index);
  std::vector<std::string> pages;
  const std::regex href("href=\"(interactive/[^\"]+\\.html)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator(); ++it)
    if (std::find(pages.begin(), pages.end(), (*it)[1].str()) == pages.end()) pages.push_back((*it)[1].str());
  // the distance matrix, the means, mode 1, the default geodesic and the symmetry results
  CHECK(pages.size() >= 5);
  for (const char* p : {"interactive/distances.html", "interactive/means.html", "interactive/mode_1.html"})
    CHECK(std::find(pages.begin(), pages.end(), p) != pages.end());
  // every file the pages refer to exists (pages, scripts, data) and the licence travels with three.js
  CHECK(fs::exists(dir + "/report/interactive/viewer/three.LICENSE.txt"));
  const std::regex script_src("src=\"([^\"]+)\"");
  for (const auto& p : pages) {
    const std::string text = read_file(dir + "/report/" + p);
    CHECK(text.find("http://") == std::string::npos);  // nothing from the network
    CHECK(text.find("https://") == std::string::npos);
    for (auto it = std::sregex_iterator(text.begin(), text.end(), script_src); it != std::sregex_iterator(); ++it) {
      INFO(p << " refers to " << (*it)[1].str());
      CHECK(fs::exists(dir + "/report/interactive/" + (*it)[1].str()));
    }
  }

  const std::string work = dir + "/browser";
  fs::create_directories(work);
  {
    const test::PageCheck c = test::open_page(chromium, index, work + "/profile", {"", work + "/index.png"});
    INFO("index.html: " << c.console_errors);
    CHECK(c.loaded);
    CHECK(c.console_errors.empty());
    REQUIRE(c.shot_ok);
    CHECK(test::distinct_colours(c.shot) > 16);
  }
  for (const auto& p : pages) {
    const test::PageCheck c =
        test::open_page(chromium, dir + "/report/" + p, work + "/profile", {"", work + "/" + fs::path(p).stem().string() + ".png"});
    INFO(p << ": status '" << c.status_text << "', console:\n" << c.console_errors);
    CHECK(c.loaded);
    if (p != "interactive/distances.html") CHECK(c.webgl == 1);  // the heat map is a 2-D canvas; WebGL comes with a click
    CHECK(c.frames >= 1);
    CHECK(c.errors == 0);
    CHECK(c.console_errors.empty());
    REQUIRE(c.shot_ok);
    // a shaded surface in correspondence colours: hundreds of colours; a blank or failed canvas
    // leaves the page's few text colours (measured: a blank page has 1-30)
    CHECK(test::distinct_colours(c.shot) > 200);
    std::printf("page %-40s first frame after %5d ms (virtual time)\n", p.c_str(), c.ms);
  }
  // a cell of the matrix without a stored geodesic (two shapes of one class) shows the pair side
  // by side: the page's link to a pair does what a click does
  const test::PageCheck c = test::open_page(chromium, dir + "/report/interactive/distances.html", work + "/profile",
                                            {"#pair=0,1", work + "/distances_pair.png"});
  INFO("distances.html#pair=0,1: status '" << c.status_text << "', console:\n" << c.console_errors);
  CHECK(c.webgl == 1);
  CHECK(c.frames >= 2);  // the heat map, then the two shapes
  CHECK(c.errors == 0);
  CHECK(c.console_errors.empty());
  REQUIRE(c.shot_ok);
  CHECK(test::distinct_colours(c.shot) > 200);
}
