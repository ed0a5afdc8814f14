#include "sim/comparison.hpp"

#include <algorithm>
#include <string>

#include "sim/snapshot.hpp"

namespace usv {

bool shared_with_comparison(const ParamSpec& spec) { return spec.key == "dt" || spec.key == "duration"; }

Overrides Overrides::unquantized() {
  Overrides o;
  o.set("chi", 0.0);
  return o;
}

std::optional<ParamError> Overrides::set(std::string_view key, double value) {
  const ParamSpec* spec = find_param(key);
  if (spec == nullptr) {
    return ParamError{std::string(key), std::string("'").append(key).append("' is not a parameter.")};
  }
  if (shared_with_comparison(*spec)) {
    return ParamError{std::string(key), std::string("The comparison runs on the main loop's samples: ")
                                            .append(key)
                                            .append(" is shared by both loops and cannot be overridden.")};
  }
  const auto table = param_table();
  const auto index = [&](const ParamSpec* s) { return s - table.data(); };
  auto it = std::find_if(items_.begin(), items_.end(), [&](const Override& o) { return index(o.spec) >= index(spec); });
  if (it != items_.end() && it->spec == spec) {
    it->value = value;
  } else {
    items_.insert(it, Override{spec, value});
  }
  return std::nullopt;
}

void Overrides::erase(std::string_view key) {
  std::erase_if(items_, [&](const Override& o) { return o.spec->key == key; });
}

Params Overrides::apply(const Params& main) const { return with_values(main, items_); }

Overrides Overrides::inverse(const Params& main) const {
  Overrides back;
  for (const Override& o : items_) {
    back.set(o.spec->key, o.spec->get(main));
    for (std::string_view key : o.spec->sets) back.set(key, find_param(key)->get(main));
  }
  return back;
}

std::vector<ParamError> validate_comparison(const Params& main, const Overrides& o) {
  std::vector<ParamError> errors = validate(o.apply(main));
  for (ParamError& e : errors) e.message = "In the comparison: " + e.message;
  return errors;
}

Lockstep::Lockstep(const Params& main, const std::optional<Overrides>& comparison) : main_(main) {
  if (comparison) {
    overrides_ = *comparison;
    cmp_.emplace(overrides_.apply(main));
  }
}

void Lockstep::step() {
  if (main_.status() != RunStatus::kRunning) return;
  main_.step();
  if (cmp_ && main_.status() == RunStatus::kRunning) cmp_->step();  // a diverged comparison ignores it
}

void Lockstep::apply_live(const Params& main) {
  main_.apply_live(main);
  if (cmp_) cmp_->apply_live(overrides_.apply(main));
}

void Lockstep::set_comparison(const Overrides& o, const Params& requested) {
  overrides_ = o;
  cmp_from_k_ = main_.sample().k;
  if (cmp_from_k_ == 0) {
    cmp_.emplace(o.apply(main_.params()));
  } else {
    cmp_.emplace(main_);
  }
  cmp_->apply_live(o.apply(requested));
}

void Lockstep::change_comparison(const Overrides& o, const Params& requested) {
  overrides_ = o;
  cmp_->apply_live(o.apply(requested));
}

void Lockstep::clear_comparison() {
  cmp_.reset();
  overrides_ = Overrides{};
  cmp_from_k_ = 0;
}

void Lockstep::swap(Params& requested) {
  const Overrides back = overrides_.inverse(requested);
  requested = overrides_.apply(requested);
  overrides_ = back;
  std::swap(main_, *cmp_);
}

std::vector<std::uint8_t> Lockstep::snapshot() const {
  SnapshotWriter w;
  std::vector<std::uint8_t> main = main_.snapshot(), cmp = cmp_ ? cmp_->snapshot() : std::vector<std::uint8_t>{};
  std::uint8_t has_cmp = cmp_ ? 1 : 0;
  w.vec(main), w.raw(has_cmp), w.vec(cmp);
  std::uint64_t n = overrides_.items().size();
  w.raw(n);
  for (const Override& o : overrides_.items()) {
    std::string key(o.spec->key);
    double value = o.value;
    w.str(key), w.raw(value);
  }
  long long from_k = cmp_from_k_;
  w.raw(from_k);
  return w.take();
}

std::optional<Lockstep> Lockstep::restore(const std::vector<std::uint8_t>& bytes) {
  SnapshotReader r(bytes);
  std::vector<std::uint8_t> main_bytes, cmp_bytes;
  std::uint8_t has_cmp = 0;
  r.vec(main_bytes), r.raw(has_cmp), r.vec(cmp_bytes);
  std::uint64_t n = 0;
  r.raw(n);
  Overrides o;
  for (std::uint64_t i = 0; i < n && r.ok(); ++i) {
    std::string key;
    double value = 0;
    r.str(key), r.raw(value);
    if (!r.ok() || o.set(key, value)) return std::nullopt;
  }
  long long from_k = 0;
  r.raw(from_k);
  if (!r.done() || has_cmp > 1) return std::nullopt;
  std::optional<Simulation> main = Simulation::restore(main_bytes), cmp;
  if (!main) return std::nullopt;
  if (has_cmp == 1 && !(cmp = Simulation::restore(cmp_bytes))) return std::nullopt;
  return Lockstep(std::move(*main), std::move(cmp), std::move(o), from_k);
}

}  // namespace usv
