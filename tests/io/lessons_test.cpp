// Every lesson in lessons/ loads, and what its notes claim is measured here
// by replaying it (the claims are in the notes' text; each assertion below
// quotes the sentence it checks).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "sim/challenge.hpp"
#include "sim/simulation.hpp"

namespace usv {
namespace {

Experiment load(const std::string& name) {
  std::ifstream in(std::string(USV_LESSONS_DIR) + "/" + name + ".json");
  std::stringstream ss;
  ss << in.rdbuf();
  const io::ParsedJson parsed = io::parse_json_object(ss.str());
  EXPECT_TRUE(parsed.error.empty()) << name << ": " << parsed.error;
  Experiment x;
  const auto errors = io::experiment_from_json(parsed.value, x);
  EXPECT_TRUE(errors.empty()) << name << ": " << (errors.empty() ? "" : errors[0].message);
  return x;
}

// Statistics of a replay over windows [a, b) of sim time (first run only: the lessons have no reset).
struct Window {
  double a, b;
  long long samples = 0, q_psi_changes = 0, q_tau_executions = 0;
  double sum_sq_error = 0, cmp_sum_sq_error = 0, max_abs_error = 0;
  double sum_sigma = 0, sum_f = 0, sum_sq_sigma_gap = 0, cmp_sum_sq_sigma_gap = 0;
  double rms() const { return std::sqrt(sum_sq_error / static_cast<double>(samples)); }
  double cmp_rms() const { return std::sqrt(cmp_sum_sq_error / static_cast<double>(samples)); }
};

void measure(const Experiment& x, std::vector<Window>& windows) {
  double prev_q_psi = NAN;
  SendOnDelta exec;  // the executions of Q(tau), as the run counts them (docs/MODEL.md, section 9)
  long long prev_exec = 0;
  replay(x, [&](const Sample& s, const Sample* c, int, const Params& p, const Params*) {
    exec.update(s.q_tau, p.exec_delta);
    const long long new_exec = exec.count() - prev_exec;
    prev_exec = exec.count();
    for (Window& w : windows) {
      if (s.t < w.a || s.t >= w.b) continue;
      ++w.samples;
      w.q_psi_changes += s.q_psi != prev_q_psi ? 1 : 0;
      w.q_tau_executions += new_exec;
      const double e = s.psi - s.psi_d;
      w.sum_sq_error += e * e;
      w.max_abs_error = std::max(w.max_abs_error, std::fabs(e));
      w.sum_sigma += s.sigma_hat;
      w.sum_f += s.f;
      w.sum_sq_sigma_gap += (s.sigma_hat - s.f) * (s.sigma_hat - s.f);
      if (c != nullptr) {
        const double ce = c->psi - c->psi_d;
        w.cmp_sum_sq_error += ce * ce;
        w.cmp_sum_sq_sigma_gap += (c->sigma_hat - c->f) * (c->sigma_hat - c->f);
      }
    }
    prev_q_psi = s.q_psi;
  });
}

TEST(LessonsTest, EveryLessonLoadsAndHasNotes) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(USV_LESSONS_DIR)) {
    if (entry.path().extension() != ".json") continue;
    ++n;
    const Experiment x = load(entry.path().stem().string());
    EXPECT_FALSE(x.title.empty()) << entry.path();
    EXPECT_TRUE(std::any_of(x.events.begin(), x.events.end(), [](const auto& e) { return e.kind == EventKind::kNote; }));
  }
  EXPECT_GE(n, 3);
  EXPECT_LE(n, 6);
}

TEST(LessonsTest, WhatQuantizationCosts) {
  std::vector<Window> w = {{10, 20}, {30, 40}, {50, 60}};
  measure(load("01-what-quantization-costs"), w);
  // "Q(ψ) changes level about 60 times a second."
  EXPECT_NEAR(w[0].q_psi_changes / 10.0, 60, 10);
  // "its messages per second fall by more than half"
  EXPECT_LT(w[1].q_psi_changes, w[0].q_psi_changes / 2);
  // "but its RMS heading error grows"
  EXPECT_GT(w[1].rms(), w[0].rms());
  // "Q(ψ) changes 1000 times a second, at every sample"
  EXPECT_EQ(w[2].q_psi_changes, 10000);
}

TEST(LessonsTest, WhyTheRudderChatters) {
  std::vector<Window> w = {{10, 20}, {30, 40}, {45, 50}};
  measure(load("02-why-the-rudder-chatters"), w);
  // "The executions of Q(τ) fall by more than half"
  EXPECT_LT(w[1].q_tau_executions, w[0].q_tau_executions / 2);
  // "and the rudder chatters again" (back at the chatter's rate of the first window)
  EXPECT_GT(w[2].q_tau_executions / 5.0, 0.25 * w[0].q_tau_executions / 10.0);
}

TEST(LessonsTest, ObserverSpeedAgainstNoise) {
  std::vector<Window> w = {{10, 40}};
  measure(load("03-observer-speed"), w);
  // "Its distance from f is less than a tenth of the fast one's"
  EXPECT_LT(std::sqrt(w[0].cmp_sum_sq_sigma_gap), 0.1 * std::sqrt(w[0].sum_sq_sigma_gap));
  // "its ship even tracks better: a lower RMS heading error"
  EXPECT_LT(w[0].cmp_rms(), w[0].rms());
}

TEST(LessonsTest, ADisturbanceToReject) {
  std::vector<Window> w = {{15, 20}, {25, 35}, {20, 35}};
  measure(load("04-a-disturbance"), w);
  const double before = w[0].sum_sigma / w[0].samples, after = w[1].sum_sigma / w[1].samples;
  // "σ̂ rises with the new f (its mean by more than 2 °/s², staying within 0.1 °/s² of f's)"
  EXPECT_GT(after - before, 2.0);
  EXPECT_NEAR(after, w[1].sum_f / w[1].samples, 0.1);
  // "the heading error stays below 0.02°"
  EXPECT_LT(w[2].max_abs_error, 0.02);
}

// An experiment from a document's text: its JSON's problem or its content's,
// and `out` left as it was on either.
// "At chi = 0.002 the error is small, but the channels carry about 25,000
// bit/s: not met." "Somewhere between chi = 0.03 and chi = 0.09 both goals
// hold." Each run judged as a live one is at 40 s: its metrics after
// settle_time, against the lesson's own challenge.
TEST(LessonsTest, TheClassChallengeHasAnAnswerBetweenItsBounds) {
  const Experiment x = load("06-the-class-challenge");
  ASSERT_TRUE(x.challenge);
  ASSERT_EQ(x.challenge->goals.size(), 2u);
  const auto at = [&](double chi) {
    Params p = x.params;
    p.chi = p.chi_psi = p.chi_r = p.chi_tau = chi;
    p.duration = 40;
    return run(p).metrics;
  };
  const Metrics fine = at(0.002);
  EXPECT_LT(fine.rms_heading_error, 0.012);
  EXPECT_NEAR(*metric_value("bits_per_s_fixed", fine), 25000, 2500);
  EXPECT_FALSE(challenge_met(*x.challenge, fine));
  int met = 0;
  double largest = 0;
  for (double chi = 0.01; chi <= 0.2; chi += 0.005) {
    if (challenge_met(*x.challenge, at(chi))) ++met, largest = chi;
  }
  EXPECT_GT(met, 0);
  EXPECT_GT(largest, 0.03);
  EXPECT_LT(largest, 0.09);
  EXPECT_FALSE(challenge_met(*x.challenge, at(0.2)));  // too coarse: the error shows
}

TEST(LessonsTest, AnExperimentFromTextSaysTheFirstProblem) {
  Experiment x;
  x.title = "before";
  EXPECT_NE(io::experiment_from_text("{\"version\": 1,", x), std::nullopt);
  const auto bad = io::experiment_from_text(R"({"version": 1, "params": {"chi": -1}})", x);
  ASSERT_TRUE(bad.has_value());
  EXPECT_NE(bad->find("chi"), std::string::npos) << *bad;
  EXPECT_EQ(x.title, "before");
  EXPECT_EQ(io::experiment_from_text(R"({"version": 1, "title": "t", "params": {"chi": 0.01}})", x), std::nullopt);
  EXPECT_EQ(x.title, "t");
  EXPECT_EQ(x.params.chi, 0.01);
}

}  // namespace
}  // namespace usv
