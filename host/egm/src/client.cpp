#include "granular/egm/client.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "granular/common/errors.hpp"

namespace granular::egm {
namespace {
/// How far back (samples, 4 ms each) a resumed motion looks for where the arm is: 8 s.
constexpr std::size_t kResumeSearch = 2000;
/// Sessions in a row that may resume a motion no further than an earlier one did.
constexpr int kResumesWithoutProgress = 3;
}  // namespace

std::size_t EgmClient::resume_sample(const motion::JointTrajectory& t, std::size_t last_sent,
                                     const JointsDeg& feedback) const {
  // The distance to the feedback is least at the sample the arm holds at, but not only
  // there: a converged arm trails its reference by up to the controller's convergence band,
  // so the samples just before the end of an approach can lie nearer the feedback than the
  // hold that follows it. Going back to them would replay the hold from its start at every
  // session, and with a hold longer than \CondTime the motion would never end. So the
  // resume is the latest sample sent within final_tolerance_deg of the nearest.
  const std::size_t first = last_sent >= kResumeSearch ? last_sent - kResumeSearch + 1 : 0;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = first; k <= last_sent; ++k)
    nearest = std::min(nearest, motion::max_joint_distance_deg(feedback, t.samples()[k]));
  for (std::size_t k = last_sent + 1; k-- > first;)
    if (motion::max_joint_distance_deg(feedback, t.samples()[k]) <=
        nearest + config_.final_tolerance_deg)
      return k;
  return last_sent;
}

/// Marks the client busy (execute / read_feedback own the packets) for a scope.
class EgmClient::BusyScope {
 public:
  explicit BusyScope(EgmClient& c) : c_(c) {
    const std::lock_guard<std::mutex> lock(c_.mutex_);
    before_ = c_.busy_;
    c_.busy_ = true;
  }
  ~BusyScope() {
    const std::lock_guard<std::mutex> lock(c_.mutex_);
    c_.busy_ = before_;
  }
  BusyScope(const BusyScope&) = delete;
  BusyScope& operator=(const BusyScope&) = delete;

 private:
  EgmClient& c_;
  bool before_ = false;
};

EgmClient::EgmClient(Clock& clock, EgmTransport& transport, EgmClientConfig config)
    : clock_(clock), transport_(transport), config_(std::move(config)), robot_(config_.robot) {}

EgmClient::~EgmClient() {
  stop_keepalive();
}

void EgmClient::start_keepalive(Nanoseconds period, KeepaliveMode mode) {
  if (period <= Nanoseconds{0}) throw std::invalid_argument("EGM keepalive: period must be > 0");
  if (keepalive_running()) return;
  if (mode == KeepaliveMode::cooperative) {
    keepalive_ = clock_.schedule_periodic("egm.keepalive", period, [this](Nanoseconds) {
      const std::lock_guard<std::mutex> lock(mutex_);
      keepalive_tick();
    });
    return;
  }
  keepalive_stop_ = false;
  keepalive_thread_ = std::thread([this, period] {
    SteadyClock own;
    while (!keepalive_stop_.load()) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        keepalive_tick();
      }
      own.sleep_for(period);
    }
  });
}

void EgmClient::stop_keepalive() {
  if (keepalive_) clock_.cancel(*keepalive_);
  keepalive_.reset();
  if (keepalive_thread_.joinable()) {
    keepalive_stop_ = true;
    keepalive_thread_.join();
  }
}

const JointsDeg& EgmClient::hold_for(const Packet& p) {
  if (!hold_ || p.kind == PacketKind::kNewSession) hold_ = p.status.feedback_deg;
  return *hold_;
}

void EgmClient::keepalive_tick() {
  if (busy_) return;
  const auto p = poll();
  if (!p) return;
  const JointsDeg hold = hold_for(*p);
  if (motion::max_joint_distance_deg(hold, p->status.feedback_deg) >
      config_.max_reference_deviation_deg) {
    ++stats_.keepalive_refused;
    return;
  }
  reply(p->from, hold);
  ++stats_.keepalive_replies;
}

bool EgmClient::from_robot(const Endpoint& from) {
  if (robot_) return from == *robot_;
  if (config_.robot_address) return from.address == *config_.robot_address;
  return true;  // the first valid sender becomes the robot (poll())
}

std::optional<EgmClient::Packet> EgmClient::poll() {
  std::optional<Packet> newest;
  while (auto d = transport_.receive()) {
    if (!from_robot(d->from)) {
      ++stats_.foreign_packets;
      continue;
    }
    auto s = parse_robot(d->bytes);
    if (!s) {
      ++stats_.bad_packets;
      continue;
    }
    if (!robot_ && !config_.robot_address) robot_ = d->from;
    const PacketKind kind = sequencer_.classify(s->seqno);
    if (kind == PacketKind::kNewSession) ++stats_.sessions;
    if (kind == PacketKind::kDuplicate) {
      ++stats_.duplicates;
      continue;
    }
    if (kind == PacketKind::kStale) {
      ++stats_.stale;
      continue;
    }
    if (newest) ++stats_.skipped;
    const bool previous_converged = session_converged_;
    session_converged_ = s->convergence_met;
    // A new session anywhere in the burst stays visible to the caller.
    if (newest && newest->kind == PacketKind::kNewSession) {
      newest = Packet{*s, PacketKind::kNewSession, d->from, newest->previous_session_converged};
    } else {
      newest = Packet{*s, kind, d->from, previous_converged};
    }
  }
  stats_.lost = sequencer_.lost();
  if (newest) last_feedback_ = newest->status.feedback_deg;
  return newest;
}

bool EgmClient::require_ready(const RobotStatus& s) {
  if (!s.motors_on) throw CellFault("EGM: the robot's motors are off");
  if (!s.rapid_running) throw CellFault("EGM: the robot's RAPID program is stopped");
  if (s.mci_error) throw CellFault("EGM: the robot reports an EGM error (session ended)");
  if (s.mci_running) return true;
  if (s.convergence_met) {  // EGMRunJoint returned on \CondTime; RAPID loops to the next
    ++stats_.between_sessions;
    return false;
  }
  throw CellFault("EGM: EGM is not running on the robot");
}

void EgmClient::reply(const Endpoint& to, const JointsDeg& q) {
  const auto ms = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(clock_.now()).count());
  const std::string bytes = make_sensor(sequencer_.next_reply_seqno(), ms, q).SerializeAsString();
  transport_.send(bytes, to);
  hold_ = q;  // what the robot now aims at: the keepalive holds it
  ++stats_.replies;
}

JointsDeg EgmClient::read_feedback(Nanoseconds timeout) {
  const BusyScope busy(*this);
  const Nanoseconds deadline = clock_.now() + timeout;
  while (clock_.now() < deadline) {
    if (auto p = poll(); p && require_ready(p->status)) {
      reply(p->from, hold_for(*p));
      return p->status.feedback_deg;
    }
    clock_.wait_for_activity(deadline);
  }
  throw CellFault(
      fmt::format("EGM: no packet from the robot within {} ms",
                  std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()));
}

ExecuteResult EgmClient::execute(const motion::JointTrajectory& t) {
  if (t.empty()) throw std::invalid_argument("EGM execute: empty trajectory");
  if (t.period() != motion::kEgmPeriod)
    throw std::invalid_argument("EGM execute: trajectory period is not 4 ms");
  const BusyScope busy(*this);
  const Nanoseconds start = clock_.now();
  ExecuteResult r;
  std::size_t next = 0;  // next sample to send
  bool first = true;
  Nanoseconds last_packet = start;
  bool all_sent = false;  // every sample sent, since all_sent_at
  Nanoseconds all_sent_at{0};
  std::optional<Nanoseconds> session_ended_at;  // between two sessions since
  std::size_t furthest_resumed = 0;             // the furthest sample a session resumed at
  int resumes_without_progress = 0;
  for (;;) {
    if (auto p = poll()) {
      const Nanoseconds now = clock_.now();
      last_packet = now;
      if (!require_ready(p->status)) {
        if (!session_ended_at) session_ended_at = now;
        if (now - *session_ended_at > config_.session_restart_timeout)
          throw CellFault(fmt::format(
              "EGM: the robot's session ended (converged) and no new one started within {} ms",
              std::chrono::duration_cast<std::chrono::milliseconds>(config_.session_restart_timeout)
                  .count()));
        continue;
      }
      session_ended_at.reset();
      const JointsDeg& fb = p->status.feedback_deg;
      if (first) {
        const double d = motion::max_joint_distance_deg(fb, t.front());
        if (d > config_.start_tolerance_deg)
          throw CellFault(
              fmt::format("EGM: the trajectory starts {:.3f} deg from the robot's position", d));
        first = false;
        if (p->kind == PacketKind::kNewSession) {
          reply(p->from, fb);  // a session starts from the robot's own feedback
          ++r.references_sent;
          next = 1;
          continue;
        }
      } else if (p->kind == PacketKind::kNewSession) {
        // The RAPID loop's next session after one that ended converged: the arm held at
        // the last reference, so the motion goes on from there. Any other restart (a comm
        // timeout or an error in the middle of a motion) fails it.
        if (!p->previous_session_converged)
          throw CellFault(
              "EGM: the robot restarted its session during the motion (comm timeout or error)");
        // The controller ignored what was sent after its session ended (the host learns of
        // the end a network delay late): go on from the sample the arm is at, so nothing is
        // skipped.
        const std::size_t resume = resume_sample(t, next > 0 ? next - 1 : 0, fb);
        const double nearest = motion::max_joint_distance_deg(fb, t.samples()[resume]);
        if (nearest > config_.start_tolerance_deg + config_.final_tolerance_deg)
          throw CellFault(fmt::format(
              "EGM: the robot's new session starts {:.3f} deg from the motion's references",
              nearest));
        // A session ends only when the arm has been still for the controller's \CondTime,
        // so a motion whose sessions keep ending without taking it further would hold the
        // arm for ever: a fault instead.
        if (resume + 1 <= furthest_resumed) {
          if (++resumes_without_progress >= kResumesWithoutProgress)
            throw CellFault(fmt::format(
                "EGM: {} sessions in a row ended before the motion went past sample {} of {}",
                resumes_without_progress, furthest_resumed, t.size()));
        } else {
          resumes_without_progress = 0;
          furthest_resumed = resume + 1;
        }
        next = resume + 1;
        if (next < t.size()) all_sent = false;
        reply(p->from, fb);  // a session starts from the robot's own feedback
        ++r.references_sent;
        ++stats_.sessions_resumed;
        continue;
      }
      const JointsDeg& ref = t.samples()[std::min(next, t.size() - 1)];
      const double dev = motion::max_joint_distance_deg(ref, fb);
      if (dev > config_.max_reference_deviation_deg)
        throw CellFault(
            fmt::format("EGM: refused a reference {:.2f} deg from the feedback (bound {:.2f} deg)",
                        dev, config_.max_reference_deviation_deg));
      reply(p->from, ref);
      ++r.references_sent;
      if (next < t.size()) ++next;
      if (next >= t.size() && !all_sent) {
        all_sent = true;
        all_sent_at = now;
      }
      if (all_sent) {
        r.final_error_deg = motion::max_joint_distance_deg(fb, t.back());
        if (r.final_error_deg <= config_.final_tolerance_deg) {
          r.final_feedback_deg = fb;
          r.elapsed = now - start;
          return r;
        }
        if (now - all_sent_at > config_.settle_timeout)
          throw CellFault(
              fmt::format("EGM: the robot did not reach the end of the trajectory ({:.3f} deg off)",
                          r.final_error_deg));
      }
    }
    const Nanoseconds now = clock_.now();
    const Nanoseconds limit =
        first ? start + config_.start_timeout : last_packet + config_.feedback_timeout;
    if (now >= limit)
      throw CellFault(first ? "EGM: no packet from the robot at the start of a motion"
                            : fmt::format("EGM: robot feedback stopped for {} ms during a motion",
                                          std::chrono::duration_cast<std::chrono::milliseconds>(
                                              now - last_packet)
                                              .count()));
    clock_.wait_for_activity(limit);
  }
}

}  // namespace granular::egm
