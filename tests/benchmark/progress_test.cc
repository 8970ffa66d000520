#include "benchmark/progress.h"

#include <catch2/catch.hpp>
#include <limits>
#include <sstream>

using namespace ssme;

TEST_CASE("Durations and bars render as documented") {
  CHECK(FormatDuration(0) == "0s");
  CHECK(FormatDuration(12.4) == "12s");
  CHECK(FormatDuration(245) == "4m05s");
  CHECK(FormatDuration(3723) == "1h02m03s");
  CHECK(FormatDuration(-1) == "?");
  CHECK(FormatDuration(std::numeric_limits<double>::infinity()) == "?");
  CHECK(RenderBar(0.5, 10) == "[#####.....]");
  CHECK(RenderBar(1.5, 4) == "[####]");
  CHECK(RenderBar(-1, 4) == "[....]");
  CHECK(RenderBar(0.3, 10) == "[###.......]");
}

TEST_CASE("Plain mode prints one line per pair, quiet prints nothing") {
  std::ostringstream plain, quiet;
  Progress p(plain, Progress::Mode::kPlain, 30, 2);
  p.Begin("m/a");
  p.Finish("m/a", 10, true);
  p.Begin("m/b");
  p.Finish("m/b", 20, false);
  p.Done();
  const std::string text = plain.str();
  CHECK(text.find("[1/2] m/a cached") == 0);
  CHECK(text.find("ETA ?") != std::string::npos);  // no computed pair yet: no rate
  CHECK(text.find("[2/2] m/b done") != std::string::npos);
  CHECK(text.find("ETA 0s") != std::string::npos);
  CHECK(text.find('\r') == std::string::npos);
  Progress q(quiet, Progress::Mode::kQuiet, 1, 1);
  q.Begin("x");
  q.Finish("x", 1, false);
  q.Done();
  CHECK(quiet.str().empty());
  std::ostringstream bar;
  Progress b(bar, Progress::Mode::kBar, 2, 1);
  b.Begin("x");
  b.Finish("x", 2, false);
  b.Done();
  CHECK(bar.str().find("\r[") == 0);
  CHECK(bar.str().find("100%") != std::string::npos);
}

TEST_CASE("A shared pass splits its time over its pairs by their work") {
  std::ostringstream out;
  Progress p(out, Progress::Mode::kPlain, 80, 3);
  p.Begin("s (2 entries)");
  p.FinishPass({"a/s", "b/s"}, {10, 30}, 40.0);
  const std::string text = out.str();
  CHECK(text.find("[1/3] a/s done (10.0 s)") == 0);
  // 30 frames left after the first pair at 1 s per frame; 40 after both.
  CHECK(text.find("ETA 1m10s") != std::string::npos);
  CHECK(text.find("[2/3] b/s done (30.0 s), ETA 40s") != std::string::npos);
}
