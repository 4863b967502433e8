// The progress of closed-loop runs in simulated seconds: an observer that
// adds each tick's advance of the robot clock to a Progress (apps/progress.h),
// so that parallel runs (twip clock) share one line.
#pragma once

#include "apps/progress.h"
#include "sim/run_observer.h"

namespace twip::apps {

class RunProgress : public sim::RunObserver {
 public:
  explicit RunProgress(Progress& progress) : progress_(progress) {}
  void OnTick(const sim::TickView& v) override {
    progress_.Add(v.t_tick - t_);
    t_ = v.t_tick;
  }

 private:
  Progress& progress_;
  double t_ = 0;  // [s] the last tick's time
};

}  // namespace twip::apps
