#include "sim/link.hpp"

#include <algorithm>
#include <cmath>

namespace usv {

LinkSettings link_settings(const Params& p, LinkChannelId c) {
  // Each channel's keys, in LinkChannelId order.
  struct Keys {
    double Params::*delay, Params::*jitter, Params::*loss, Params::*burst, Params::*budget;
  };
  static constexpr Keys kKeys[] = {
      {&Params::delay_psi, &Params::jitter_psi, &Params::loss_psi, &Params::burst_psi, &Params::budget_psi},
      {&Params::delay_r, &Params::jitter_r, &Params::loss_r, &Params::burst_r, &Params::budget_r},
      {&Params::delay_tau, &Params::jitter_tau, &Params::loss_tau, &Params::burst_tau, &Params::budget_tau}};
  const Keys& k = kKeys[static_cast<std::size_t>(c)];
  return {static_cast<long long>(p.*k.delay), static_cast<long long>(p.*k.jitter), p.*k.loss, p.*k.burst,
          p.*k.budget};
}

bool link_active(const Params& p) {
  for (LinkChannelId c : {LinkChannelId::kPsi, LinkChannelId::kR, LinkChannelId::kTau}) {
    if (!link_settings(p, c).ideal()) return true;
  }
  return false;
}

LinkChannel::LinkChannel(const LinkSettings& s, std::uint64_t seed, double q, int message_bits)
    : rng_(seed), last_sent_(q), held_(q) {
  bits_ = message_bits;
  set_settings(s);  // the bucket starts full
  observe(q);
}

void LinkChannel::set_settings(const LinkSettings& s) {
  const bool bucket_was_on = s_.budget > 0;
  s_ = s;
  // The burst chain: p_bg = 1 / burst, p_gb = loss / (burst (1 - loss)), so
  // that the chain is bad a fraction `loss` of the time; its state stays.
  p_bg_ = p_gb_ = 0;
  if (s_.burst > 1 && s_.loss > 0) {
    p_bg_ = 1.0 / s_.burst;
    p_gb_ = s_.loss / (s_.burst * (1.0 - s_.loss));
  }
  // A bucket switched on starts full; a changed budget keeps its tokens up
  // to its new depth.
  resize_bucket(bits_);
  tokens_ = bucket_was_on ? std::min(tokens_, depth_) : depth_;
}

void LinkChannel::send(long long k, double q, int message_bits) {
  last_sent_ = q;
  ++stats_.sent;
  stats_.bits_sent += message_bits;
  // The draws, in this order: the burst chain's step (or one loss draw),
  // then the jitter.
  bool lost = false;
  if (s_.burst > 1 && s_.loss > 0) {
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
  in_flight_.push_back({seq, k + d, q});
  next_arrival_ = std::min(next_arrival_, k + d);
}

// The receiver: every message that has arrived, in send order; it holds the
// newest-sent, and one older than the one it holds is stale. Without jitter
// the messages arrive in send order, so the first one still on its way ends
// the scan.
void LinkChannel::receive(long long k) {
  next_arrival_ = kNever;
  for (std::size_t i = head_; i < in_flight_.size(); ++i) {
    Message& m = in_flight_[i];
    if (m.seq < 0) continue;  // taken already
    if (m.arrive > k) {
      next_arrival_ = std::min(next_arrival_, m.arrive);
      if (s_.jitter == 0) break;
      continue;
    }
    if (m.seq < held_seq_) {
      ++stats_.stale;
    } else {
      take(m.seq, m.value);
    }
    m.seq = -1;
  }
  while (head_ < in_flight_.size() && in_flight_[head_].seq < 0) ++head_;
  // The front that is taken goes, now and then (amortized, no shifting per sample).
  if (head_ == in_flight_.size()) {
    in_flight_.clear();
    head_ = 0;
  } else if (head_ >= 64 && 2 * head_ >= in_flight_.size()) {
    in_flight_.erase(in_flight_.begin(), in_flight_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

void LinkChannel::take(long long seq, double value) {
  held_ = value;
  held_seq_ = seq;
  ++stats_.delivered;
}

}  // namespace usv
