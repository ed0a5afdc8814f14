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

}  // namespace usv
