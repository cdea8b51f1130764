// Opens the demo's HTML report in headless Chromium (Debian's chromium package) and checks, as a
// user looking at it would, that the 3-D canvas and the plots rendered: the page's own readback
// of the WebGL frame, plotly's SVG elements, no script errors, and a screenshot that is not
// blank. The screenshot is kept at <build>/apps/report-screenshot.png.

#include <png.h>

#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "run_cli.h"

namespace clutterfly::cli {
namespace {

using ::testing::HasSubstr;

constexpr const char* kChromium = "/usr/bin/chromium";

// Runs headless Chromium with a fresh profile; returns stdout (stderr to `log`).
std::string RunChromium(const std::string& arguments, const std::string& profile,
                        const std::string& log) {
  const std::string command =
      std::string(kChromium) +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --disable-default-apps --disable-extensions --mute-audio --hide-scrollbars"
      " --use-angle=swiftshader --enable-unsafe-swiftshader"
      " --enable-logging=stderr --v=0 --user-data-dir='" + profile + "' " + arguments +
      " 2>'" + log + "'";
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[65536];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  ::pclose(pipe);
  return out;
}

struct Image {
  int width{0};
  int height{0};
  std::vector<unsigned char> rgba;
};

bool ReadPng(const std::string& path, Image* image) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return false;
  png.format = PNG_FORMAT_RGBA;
  image->width = static_cast<int>(png.width);
  image->height = static_cast<int>(png.height);
  image->rgba.resize(PNG_IMAGE_SIZE(png));
  const bool ok = png_image_finish_read(&png, nullptr, image->rgba.data(), 0, nullptr) != 0;
  png_image_free(&png);
  return ok;
}

// Standard deviation of luminance over a rectangle (pixels), and the number of distinct colours
// (5 bits per channel).
std::pair<double, int> Variation(const Image& im, int x0, int y0, int x1, int y1) {
  double sum = 0, sum2 = 0;
  int count = 0;
  std::vector<bool> seen(1 << 15, false);
  int colours = 0;
  for (int y = std::max(0, y0); y < std::min(im.height, y1); ++y) {
    for (int x = std::max(0, x0); x < std::min(im.width, x1); ++x) {
      const unsigned char* p = &im.rgba[4 * (static_cast<size_t>(y) * im.width + x)];
      const double lum = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      sum += lum;
      sum2 += lum * lum;
      ++count;
      const int key = (p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3);
      if (!seen[key]) {
        seen[key] = true;
        ++colours;
      }
    }
  }
  if (count == 0) return {0.0, 0};
  const double mean = sum / count;
  return {std::sqrt(std::max(0.0, sum2 / count - mean * mean)), colours};
}

std::string Attribute(const std::string& dom, const std::string& name) {
  const std::regex re(name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(dom, m, re) ? m[1].str() : "";
}

TEST(BrowserTest, DemoReportRendersInHeadlessChromium) {
  if (!CLUTTERFLY_HAVE_PLANNER) GTEST_SKIP() << "built without the planning module: no demo";
  if (!std::filesystem::exists(kChromium)) {
    GTEST_SKIP() << "no " << kChromium << " (scripts/setup.sh installs Debian's chromium)";
  }
  TempDir dir;
  const CliRun demo = RunCli("demo --quiet --out '" + dir.File("demo") + "'");
  ASSERT_EQ(demo.exit_code, 0) << demo.err;
  const std::string report = dir.File("demo/report.html");
  ASSERT_TRUE(std::filesystem::exists(report)) << demo.out;

  // 1. The DOM after the scripts ran: the page records what it drew on <body>.
  const std::string dom =
      RunChromium("--virtual-time-budget=20000 --dump-dom 'file://" + report + "'",
                  dir.File("profile-dom"), dir.File("chromium-dom.log"));
  ASSERT_THAT(dom, HasSubstr("<body")) << Slurp(dir.File("chromium-dom.log"));
  EXPECT_EQ(Attribute(dom, "data-scene"), "rendered")
      << "3-D view: " << Attribute(dom, "data-scene");
  EXPECT_GT(std::atoi(Attribute(dom, "data-scene-colors").c_str()), 50)
      << "the WebGL frame read back by the page is (nearly) one colour";
  EXPECT_GT(std::atof(Attribute(dom, "data-scene-std").c_str()), 5.0);
  EXPECT_EQ(Attribute(dom, "data-plots"), "rendered:5");  // position, error, speed, rotors, limits
  EXPECT_EQ(Attribute(dom, "data-ready"), "1");
  for (const char* id : {"plot-position", "plot-error", "plot-speed", "plot-rotors"}) {
    const size_t at = dom.find(std::string("id=\"") + id + "\"");
    ASSERT_NE(at, std::string::npos) << id;
    EXPECT_NE(dom.find("main-svg", at), std::string::npos) << id << " has no plotly SVG";
  }
  // The demo's plan has no jerk limit (that panel is not drawn) and the default body-rate limit.
  EXPECT_EQ(Attribute(dom, "data-limit-panels").find("jerk"), std::string::npos);
  EXPECT_NE(Attribute(dom, "data-limit-panels").find("body rate"), std::string::npos);
  // No script error caught by the page, none in Chromium's console log.
  const std::regex errors_re("<pre id=\"report-errors\">([^<]*)</pre>");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, errors_re));
  EXPECT_EQ(m[1].str(), "") << "script errors in the page";
  const std::string log = Slurp(dir.File("chromium-dom.log"));
  EXPECT_EQ(log.find("Uncaught"), std::string::npos) << log;
  EXPECT_EQ(log.find(":ERROR:CONSOLE"), std::string::npos) << log;

  // 2. A screenshot, as a person would see the top of the page; kept for looking at.
  const std::string shot = dir.File("report.png");
  RunChromium("--window-size=1440,2000 --virtual-time-budget=20000 --screenshot='" + shot +
                  "' 'file://" + report + "'",
              dir.File("profile-shot"), dir.File("chromium-shot.log"));
  Image image;
  ASSERT_TRUE(ReadPng(shot, &image)) << Slurp(dir.File("chromium-shot.log"));
  EXPECT_EQ(image.width, 1440);
  const auto [page_std, page_colours] = Variation(image, 0, 0, image.width, image.height);
  EXPECT_GT(page_std, 10.0);
  EXPECT_GT(page_colours, 200);
  // The 3-D view sits left of the statistics, below the cards: it must not be a flat fill.
  const auto [scene_std, scene_colours] = Variation(image, 60, 330, 900, 880);
  EXPECT_GT(scene_std, 5.0) << "the 3-D view area of the screenshot is blank";
  EXPECT_GT(scene_colours, 50);
  std::filesystem::copy_file(shot, std::string(CLUTTERFLY_SCREENSHOT),
                             std::filesystem::copy_options::overwrite_existing);
}

// Issue 14: a plan limited in jerk and body rate gets those panels in the limits plot, drawn by
// plotly (their axis titles are in its SVG), beside speed, acceleration, thrust and tilt.
TEST(BrowserTest, JerkAndBodyRatePanelsAreDrawnWhenLimited) {
  if (!CLUTTERFLY_HAVE_PLANNER) GTEST_SKIP() << "built without the planning module";
  if (!std::filesystem::exists(kChromium)) {
    GTEST_SKIP() << "no " << kChromium << " (scripts/setup.sh installs Debian's chromium)";
  }
  TempDir dir;
  const CliRun plan = RunCli("plan forest --max-jerk 30 --max-body-rate 6 --quiet --out '" + dir.File("t.json") + "'");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const CliRun report = RunCli("report '" + dir.File("t.json") + "' --no-sim --quiet -o '" + dir.File("r.html") + "'");
  ASSERT_EQ(report.exit_code, 0) << report.err;
  const std::string dom =
      RunChromium("--virtual-time-budget=20000 --dump-dom 'file://" + dir.File("r.html") + "'",
                  dir.File("profile-dom"), dir.File("chromium-dom.log"));
  ASSERT_THAT(dom, HasSubstr("<body")) << Slurp(dir.File("chromium-dom.log"));
  EXPECT_EQ(Attribute(dom, "data-ready"), "1");
  EXPECT_EQ(Attribute(dom, "data-limit-panels"),
            "speed [m/s]|acceleration [m/s²]|thrust |a + g| [m/s²]|tilt [deg]|jerk [m/s³]|body rate [rad/s]");
  const size_t at = dom.find("id=\"plot-limits\"");
  ASSERT_NE(at, std::string::npos);
  const size_t svg = dom.find("main-svg", at);
  ASSERT_NE(svg, std::string::npos) << "the limits plot has no plotly SVG";
  EXPECT_NE(dom.find(">jerk [m/s³]<", svg), std::string::npos) << "no jerk axis drawn";
  EXPECT_NE(dom.find(">body rate [rad/s]<", svg), std::string::npos) << "no body-rate axis drawn";
  const std::regex errors_re("<pre id=\"report-errors\">([^<]*)</pre>");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, errors_re));
  EXPECT_EQ(m[1].str(), "") << "script errors in the page";
}

}  // namespace
}  // namespace clutterfly::cli
