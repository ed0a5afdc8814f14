// The link of each channel (docs/MODEL.md, section 14; beyond the paper):
// Q(psi) and Q(r) travel from the ship to the controller, Q(tau) back, each
// over a channel that may delay, jitter, lose and ration its messages. With
// every setting 0 the link is the paper's ideal one and is not simulated at
// all (Simulation skips it), so the default run is unchanged to the bit.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

#include "sim/params.hpp"

namespace usv {

// splitmix64 (Steele, Lea and Flood 2014; Vigna's reference code): the
// state advances by the golden gamma and is mixed into each output.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed = 0) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // u in [0, 1): the top 53 bits, u = (x >> 11) 2^-53.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

// One channel's settings (the per-channel keys of Params).
struct LinkSettings {
  long long delay = 0;   // samples
  long long jitter = 0;  // samples
  double loss = 0;       // probability
  double burst = 0;      // mean burst length; <= 1: independent losses
  double budget = 0;     // bit/s; 0 = unlimited
  bool ideal() const { return delay == 0 && jitter == 0 && loss == 0 && budget == 0; }
};

enum class LinkChannelId { kPsi = 0, kR = 1, kTau = 2 };
LinkSettings link_settings(const Params& p, LinkChannelId c);
// Whether any channel's link is not ideal (only then is the link simulated).
bool link_active(const Params& p);

// What one channel did over a run.
struct LinkStats {
  long long sent = 0;             // messages the sender put on the channel
  long long lost = 0;             // ... of which lost
  long long not_sent_budget = 0;  // samples whose change found too few tokens
  long long stale = 0;            // arrived older than the value held: dropped
  long long delivered = 0;        // arrived and taken by the receiver
  long long bits_sent = 0;        // fixed-length index bits of the messages sent
  long long samples = 0;          // samples seen
  double sum_abs_gap = 0, max_abs_gap = 0;  // |receiver's value - sender's current value|
  long long sum_age = 0, max_age = 0;       // samples since they last agreed (0: agree)
};

class LinkChannel {
 public:
  LinkChannel() = default;
  // The first sample: it sets the sender's last value and the receiver's
  // held value to q, and is not a message; the token bucket starts full.
  LinkChannel(const LinkSettings& s, std::uint64_t seed, double q, int message_bits);
  // Sample k >= 1: the sender's quantized value q (a message costs
  // message_bits); answers the value the receiver holds after this sample.
  double step(long long k, double q, int message_bits, double dt);
  // New settings between two samples (a live change): what is on its way
  // keeps its arrival, the burst chain its state.
  void set_settings(const LinkSettings& s);
  double held() const { return held_; }
  const LinkStats& stats() const { return stats_; }
  // Every field, for a snapshot (sim/snapshot.hpp): written or read.
  template <class Archive>
  void fields(Archive& ar) {
    ar.raw(s_), ar.raw(rng_), ar.raw(p_gb_), ar.raw(p_bg_), ar.raw(bad_), ar.raw(depth_), ar.raw(tokens_);
    ar.raw(bits_), ar.raw(last_sent_), ar.raw(held_), ar.raw(held_seq_), ar.raw(next_seq_), ar.raw(since_agreed_);
    ar.vec(in_flight_), ar.raw(head_), ar.raw(next_arrival_), ar.raw(stats_);
  }

 private:
  struct Message {
    long long seq;     // send order
    long long arrive;  // sample of arrival
    double value;
  };
  // The bucket's depth for messages of `bits`: max(budget / 10, bits).
  void resize_bucket(int bits) {
    bits_ = bits;
    depth_ = std::max(s_.budget / 10.0, static_cast<double>(bits));
  }
  void send(long long k, double q, int message_bits);
  void receive(long long k);
  void take(long long seq, double value) {
    held_ = value;
    held_seq_ = seq;
    ++stats_.delivered;
  }
  void observe(double q);

  LinkSettings s_;
  SplitMix64 rng_;
  double p_gb_ = 0, p_bg_ = 0;  // the burst chain's good -> bad and bad -> good
  bool bad_ = false;            // the chain's state; it starts good
  double depth_ = 0, tokens_ = 0;
  int bits_ = 0;  // of one message, for the depth
  double last_sent_ = 0, held_ = 0;
  long long held_seq_ = -1, next_seq_ = 0;
  long long since_agreed_ = 0;
  // On their way, [head_, end): ordered by arrival, then by send order (a
  // message goes in behind every one that arrives no later), so that the
  // receiver takes them from the front; [0, head_) taken.
  std::vector<Message> in_flight_;
  std::size_t head_ = 0;
  long long next_arrival_ = kNever;  // the front's arrival
  static constexpr long long kNever = 1LL << 62;
  LinkStats stats_;
};

// Inline, with what it calls: it runs three times a sample in the loop's
// hot path.
inline double LinkChannel::step(long long k, double q, int message_bits, double dt) {
  // The sender: a message when its value differs from the last one it sent,
  // if the bucket (refilled first) holds its bits.
  const bool bucket = s_.budget > 0;
  if (bucket) {
    if (message_bits != bits_) resize_bucket(message_bits);  // the step changed: the depth with it
    tokens_ = std::min(depth_, tokens_ + s_.budget * dt);
  }
  if (q != last_sent_) {
    // Two calls of the inline send, one a path: with one call and the
    // bucket tested twice the loop ran 5.6% more instructions (callgrind).
    if (!bucket) {
      send(k, q, message_bits);
    } else if (tokens_ < message_bits) {
      ++stats_.not_sent_budget;  // tried again at the next sample
    } else {
      tokens_ -= message_bits;
      send(k, q, message_bits);
    }
  }
  if (next_arrival_ <= k) receive(k);
  observe(q);
  return held_;
}

// Inline too (Q(tau) sends at most samples); the draws, in this order: the
// burst chain's step (or one loss draw), then the jitter.
inline void LinkChannel::send(long long k, double q, int message_bits) {
  last_sent_ = q;
  ++stats_.sent;
  stats_.bits_sent += message_bits;
  bool lost = false;
  if (p_bg_ > 0) {  // bursts on (burst > 1 and loss > 0)
    const double u = rng_.uniform();
    bad_ = bad_ ? !(u < p_bg_) : (u < p_gb_);
    lost = bad_;
  } else if (s_.loss > 0) {
    lost = rng_.uniform() < s_.loss;
  }
  const long long seq = next_seq_++;
  if (lost) {
    ++stats_.lost;
    return;
  }
  long long d = s_.delay;
  // u (jitter + 1) >= 0: truncation is its floor.
  if (s_.jitter > 0) d += static_cast<long long>(rng_.uniform() * static_cast<double>(s_.jitter + 1));
  if (d == 0 && head_ == in_flight_.size()) {  // nothing on its way: taken at once
    take(seq, q);
    return;
  }
  // In behind every message that arrives no later (with jitter, a few may
  // arrive after it; without, none).
  const long long arrive = k + d;
  in_flight_.push_back({seq, arrive, q});
  std::size_t i = in_flight_.size() - 1;
  for (; i > head_ && in_flight_[i - 1].arrive > arrive; --i) in_flight_[i] = in_flight_[i - 1];
  in_flight_[i] = {seq, arrive, q};
  next_arrival_ = in_flight_[head_].arrive;
}

// The receiver: every message that has arrived, in send order (they are at
// the front, and all arrive at this sample: the receiver runs at every
// sample one is due); it holds the newest-sent, and one older than the one
// it holds is stale.
inline void LinkChannel::receive(long long k) {
  const std::size_t n = in_flight_.size();
  std::size_t i = head_;
  for (; i < n && in_flight_[i].arrive <= k; ++i) {
    const Message& m = in_flight_[i];
    if (m.seq < held_seq_) {
      ++stats_.stale;
    } else {
      take(m.seq, m.value);
    }
  }
  head_ = i;
  if (head_ == n) {
    in_flight_.clear();
    head_ = 0;
    next_arrival_ = kNever;
    return;
  }
  next_arrival_ = in_flight_[head_].arrive;
  // The taken front goes now and then (amortized: no shifting per sample).
  if (head_ >= 64 && 2 * head_ >= n) {
    in_flight_.erase(in_flight_.begin(), in_flight_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

// How far the receiver is from the sender's value now, and for how long.
// Without branches (whether they agree changes from sample to sample): when
// they agree the gap and the age are 0, which add nothing to the sums and
// cannot raise the maxima.
inline void LinkChannel::observe(double q) {
  ++stats_.samples;
  const double gap = std::fabs(held_ - q);
  since_agreed_ = (since_agreed_ + 1) * static_cast<long long>(gap != 0);
  stats_.sum_abs_gap += gap;
  stats_.max_abs_gap = std::max(stats_.max_abs_gap, gap);
  stats_.sum_age += since_agreed_;
  stats_.max_age = std::max(stats_.max_age, since_agreed_);
}

}  // namespace usv
