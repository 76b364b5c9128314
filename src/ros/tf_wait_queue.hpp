// Messages that wait for their frame's transform: a tf2_ros::MessageFilter (the message's stamp, into one target
// frame) bounded in count, and in wall time, so that a map that arrives before its transform is taken once the
// transform comes, and one whose transform never comes is refused by name instead of waiting for ever. The wait
// is on wall time: under a frozen sim clock ROS time never passes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <sstream>
#include <string>

#include <boost/shared_ptr.hpp>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/message_filter.h>

namespace lava::rosnode {

/// Every callback runs on the node handle's callback queue (the spinner thread), as do add() and the expiry timer.
template <class M>
class TfWaitQueue {
 public:
  using Ptr = boost::shared_ptr<const M>;
  /// A message whose transform from its frame to the target frame at its stamp is in the buffer now.
  using Ready = std::function<void(const Ptr&)>;
  /// A message given up on, and why (names the frames, the stamp and what tf2 says).
  using Refused = std::function<void(const Ptr&, const std::string&)>;

  /// At most `size` messages wait, each at most `wait_s` [s] of wall time.
  TfWaitQueue(ros::NodeHandle& nh, tf2_ros::Buffer& tf, const std::string& target, std::uint32_t size, double wait_s,
              Ready ready, Refused refused)
      : tf_(tf), target_(target), size_(size), wait_(wait_s), filter_(tf, target, size, nh), ready_(std::move(ready)),
        refused_(std::move(refused)) {
    filter_.registerCallback(std::function<void(const Ptr&)>([this](const Ptr& m) { onReady(m); }));
    filter_.registerFailureCallback(
        [this](const Ptr& m, tf2_ros::filter_failure_reasons::FilterFailureReason r) { onFailure(m, r); });
    timer_ = nh.createWallTimer(ros::WallDuration(std::clamp(wait_s / 4, 0.02, 0.25)),
                                [this](const ros::WallTimerEvent&) { expire(); });
  }

  /// Queues a message (frame_id not empty); `ready` follows as soon as its transform is known, maybe at once.
  void add(const Ptr& m) {
    pending_.push_back({m, ros::WallTime::now()});
    filter_.add(m);
  }

  /// Messages waiting now.
  std::size_t waiting() const { return pending_.size(); }

 private:
  struct Pending {
    Ptr msg;
    ros::WallTime since;
  };

  bool forget(const Ptr& m) {
    const auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.msg == m; });
    if (it == pending_.end()) return false;
    pending_.erase(it);
    return true;
  }

  void onReady(const Ptr& m) {
    if (forget(m)) ready_(m);
  }

  void onFailure(const Ptr& m, tf2_ros::filter_failure_reasons::FilterFailureReason r) {
    if (!forget(m)) return;
    std::ostringstream why;
    why << "no transform from '" << m->header.frame_id << "' to '" << target_ << "' at its stamp "
        << m->header.stamp.toSec() << " s: ";
    if (r == tf2_ros::filter_failure_reasons::OutTheBack)
      why << "the stamp is older than tf2's buffer holds";
    else
      why << "dropped while waiting (more than " << size_ << " maps waited for their transforms, the oldest goes "
          << "first; or tf2 failed to transform)";
    refused_(m, why.str());
  }

  /// Refuses the messages that waited longer than `wait_`. The filter cannot drop one message: it is emptied and
  /// the others are queued again, keeping their arrival times.
  void expire() {
    const ros::WallTime now = ros::WallTime::now();
    const auto late = [&](const Pending& p) { return (now - p.since).toSec() > wait_; };
    if (std::none_of(pending_.begin(), pending_.end(), late)) return;
    filter_.clear();
    std::deque<Pending> all;
    all.swap(pending_);
    for (const Pending& p : all) {
      std::string error;
      const bool can = tf_.canTransform(target_, p.msg->header.frame_id, p.msg->header.stamp, &error);
      if (late(p) && !can) {
        std::ostringstream why;
        why << "no transform from '" << p.msg->header.frame_id << "' to '" << target_ << "' at its stamp "
            << p.msg->header.stamp.toSec() << " s within " << wait_ << " s of wall time (" << error << ")";
        refused_(p.msg, why.str());
      } else {
        pending_.push_back(p);
        filter_.add(p.msg);
      }
    }
  }

  tf2_ros::Buffer& tf_;
  std::string target_;
  std::uint32_t size_;
  double wait_;
  tf2_ros::MessageFilter<M> filter_;
  Ready ready_;
  Refused refused_;
  std::deque<Pending> pending_;
  ros::WallTimer timer_;
};

}  // namespace lava::rosnode
