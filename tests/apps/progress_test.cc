// The progress line of the long commands (apps/progress.h): its text and
// estimate against hand arithmetic with a fake clock, the redraw throttle,
// the lines logged above it, and silence off a terminal.
#include "apps/progress.h"

#include <cmath>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace twip::apps {
namespace {

struct Fake {
  double t = 100;  // [s] the fake wall clock
  std::ostringstream out;
  ProgressOptions Options(bool terminal) {
    ProgressOptions o;
    o.terminal = terminal;
    o.now = [this] { return t; };
    o.out = &out;
    o.width = 10;
    return o;
  }
};

TEST(Progress, ClockFormatsMinutesHoursAndUnknown) {
  EXPECT_EQ(FormatClock(0), "0:00");
  EXPECT_EQ(FormatClock(59.4), "0:59");
  EXPECT_EQ(FormatClock(61), "1:01");
  EXPECT_EQ(FormatClock(3725), "1:02:05");
  EXPECT_EQ(FormatClock(-1), "--:--");
  EXPECT_EQ(FormatClock(std::nan("")), "--:--");
  EXPECT_EQ(FormatClock(INFINITY), "--:--");
}

TEST(Progress, EstimateIsElapsedTimesWorkLeftOverWorkDone) {
  Fake f;
  Progress p("twip run", 20, "s", 0, f.Options(true));
  // 5 of 20 s in 10 s: 15 s of work left at 0.5 s/s -> 30 s; a quarter of 10 characters.
  EXPECT_EQ(p.Line(5, 10, ""), "twip run [##........] 5/20 s, 0:10 elapsed, 0:30 left");
  EXPECT_EQ(p.Line(2.5, 10, "x"), "twip run [#.........] 2.5/20 s, 0:10 elapsed, 1:10 left, x");
  // Nothing done yet: no estimate; all done: none left.
  EXPECT_EQ(p.Line(0, 3, ""), "twip run [..........] 0/20 s, 0:03 elapsed, --:-- left");
  EXPECT_EQ(p.Line(20, 40, ""), "twip run [##########] 20/20 s, 0:40 elapsed, 0:00 left");
}

TEST(Progress, ResumedWorkDoesNotCountAsThisInvocationsSpeed) {
  Fake f;
  Progress p("twip rollout", 100, "runs", 10, f.Options(true));
  // 20 runs of this invocation in 40 s, 70 left: 140 s.
  EXPECT_EQ(p.Line(30, 40, "0.5 runs/s"),
            "twip rollout [###.......] 30/100 runs, 0:40 elapsed, 2:20 left, 0.5 runs/s");
}

TEST(Progress, TerminalRedrawsOneLineAtMostEveryIntervalAndAlwaysTheEnd) {
  Fake f;
  Progress p("twip render", 4, "s", 0, f.Options(true));
  f.t += 1;
  p.Update(1);  // drawn (the first)
  f.t += 0.05;
  p.Update(1.5);  // within 0.1 s: not drawn
  f.t += 0.95;
  p.Update(2);  // drawn, padded over nothing (same length)
  f.t += 0.01;
  p.Update(4);  // the end: always drawn
  p.Finish();
  p.Finish();  // once
  p.Update(3);  // after Finish: ignored
  EXPECT_EQ(f.out.str(),
            "\rtwip render [##........] 1/4 s, 0:01 elapsed, 0:03 left"
            "\rtwip render [#####.....] 2/4 s, 0:02 elapsed, 0:02 left"
            "\rtwip render [##########] 4/4 s, 0:02 elapsed, 0:00 left\n");
}

TEST(Progress, ShorterLinesArePaddedAndLogLinesGoAboveTheBar) {
  Fake f;
  Progress p("t", 10, "runs", 0, f.Options(true));
  f.t += 1;
  p.Update(1, "long detail");
  const std::string first = "t [#.........] 1/10 runs, 0:01 elapsed, 0:09 left, long detail";
  f.t += 1;
  p.Update(2);
  const std::string second = "t [##........] 2/10 runs, 0:02 elapsed, 0:08 left";
  p.Log("iteration 1");
  p.Finish();
  EXPECT_EQ(f.out.str(), "\r" + first + "\r" + second + std::string(first.size() - second.size(), ' ') + "\r" +
                             std::string(second.size(), ' ') + "\riteration 1\n\r" + second + "\n");
}

TEST(Progress, OffATerminalOnlyTheLoggedLinesArePrinted) {
  Fake f;
  {
    Progress p("twip clock", 3, "s", 0, f.Options(false));
    for (int i = 1; i <= 3; ++i) {
      f.t += 1;
      p.Update(i);
    }
    p.Log("noisy done");
    p.Add(1);
  }  // the destructor finishes
  EXPECT_EQ(f.out.str(), "noisy done\n");
}

TEST(Progress, WorkersAddingAtOnceSumExactly) {
  Fake f;
  ProgressOptions o = f.Options(true);
  o.min_interval = 1e9;  // only the first and the last line
  Progress p("w", 4000, "ticks", 0, o);
  std::vector<std::thread> workers;
  for (int k = 0; k < 4; ++k) {
    workers.emplace_back([&p] {
      for (int i = 0; i < 1000; ++i) p.Add(1);
    });
  }
  for (auto& w : workers) w.join();
  p.Finish();
  const std::string s = f.out.str();
  EXPECT_NE(s.find("4000/4000 ticks"), std::string::npos) << s;
  EXPECT_EQ(s.back(), '\n');
}

}  // namespace
}  // namespace twip::apps
