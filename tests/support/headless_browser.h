#pragma once
// Headless Chromium for the report's pages (the browser test and bench/report_page_bench): one
// run per page gives the DOM after load, the page's own status element (report/interactive.h:
// data-frames, data-errors, data-webgl, data-ms), uncaught errors from the browser's log and,
// optionally, a screenshot, with the network cut off (a dead proxy). WebGL without a GPU comes from SwiftShader; the GPU thread runs in the
// browser process (--in-process-gpu), which saves starting a GPU process (about 1 s here).
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>

#include "atlas/core/file_util.h"
#include "png_read.h"
#include "subprocess.h"

namespace atlas::test {

// $ATLAS_CHROMIUM, else Debian's chromium (or another Chrome) where it is installed; "" if none.
inline std::string find_chromium() {
  if (const char* e = std::getenv("ATLAS_CHROMIUM")) return e;
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (std::filesystem::exists(p)) return p;
  return "";
}

struct PageCheck {
  bool loaded = false;                     ///< the browser exited 0 and printed the DOM
  int frames = -1, errors = -1, webgl = -1, ms = -1;  ///< the page's status (-1: no status element)
  std::string status_text, console_errors; ///< the status element's text; uncaught errors logged
  PngPixels shot;
  bool shot_ok = false;                    ///< a screenshot was asked for, written and decoded
  double seconds = 0;                      ///< the browser's whole run
};

struct PageOptions {
  std::string fragment;     ///< appended to the file URL ("#pair=0,1")
  std::string screenshot;   ///< PNG path, "" for none
  int virtual_ms = 8000;    ///< virtual time budget (timers and frames run without waiting); 0: none,
                            ///< the DOM is taken at the load event and data-ms is real time
};

inline PageCheck open_page(const std::string& chromium, const std::string& page, const std::string& profile_dir,
                           const PageOptions& o = {}) {
  std::vector<std::string> args = {"--headless", "--no-sandbox", "--no-first-run", "--disable-extensions",
                                   "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--in-process-gpu",
                                   "--user-data-dir=" + profile_dir, "--window-size=1100,900", "--hide-scrollbars",
                                   "--enable-logging=stderr", "--v=0", "--dump-dom",
                                   // the network off: every request that is not a file goes to a
                                   // proxy on a closed port and fails (file:// pages never use it)
                                   "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>"};
  if (o.virtual_ms > 0) args.push_back("--virtual-time-budget=" + std::to_string(o.virtual_ms));
  if (!o.screenshot.empty()) {
    std::filesystem::remove(o.screenshot);
    args.push_back("--screenshot=" + o.screenshot);
  }
  args.push_back("file://" + std::filesystem::absolute(page).string() + o.fragment);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_process(chromium, args, {120, 0, {}});
  PageCheck c;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.loaded = r.status == 0 && r.output.find("</html>") != std::string::npos;
  const std::regex status(R"re(<div id="status" data-frames="(-?\d+)" data-errors="(-?\d+)" data-webgl="(-?\d+)" data-ms="(-?\d+)">([^<]*))re");
  std::smatch m;
  if (std::regex_search(r.output, m, status)) {
    c.frames = std::stoi(m[1]);
    c.errors = std::stoi(m[2]);
    c.webgl = std::stoi(m[3]);
    c.ms = std::stoi(m[4]);
    c.status_text = m[5];
  }
  // Chromium logs every console message at INFO level ("INFO:CONSOLE"), whatever its level, so
  // console.error is counted by the page itself (data-errors); from the log: uncaught exceptions
  // and failed loads
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    if (line.find(":CONSOLE") != std::string::npos &&
        (line.find("Uncaught") != std::string::npos || line.find("Failed to load") != std::string::npos))
      c.console_errors += line + "\n";
  c.shot_ok = !o.screenshot.empty() && std::filesystem::exists(o.screenshot) && read_png(read_file(o.screenshot), c.shot);
  return c;
}

}  // namespace atlas::test
