#include "io/io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <array>

#include "render/picture.hpp"
#include "sim/metric_table.hpp"
#include "sim/sensitivity.hpp"

#include <cmath>
#include <functional>
#include <set>

namespace usv::io {
namespace {


bool is_extra(std::string_view key, std::span<const std::string_view> extra) {
  for (auto e : extra) {
    if (e == key) return true;
  }
  return false;
}

}  // namespace

std::optional<ParamError> value_from_json(const ParamSpec& spec, const json& value, double& out) {
  const std::string key(spec.key);
  if (spec.type == ParamType::kChoice) {
    if (!value.is_string()) return ParamError{key, key + " must be a string naming one of its choices."};
    Params probe;
    if (auto e = set_param_from_text(probe, key, value.get_ref<const std::string&>())) return e;
    out = spec.get(probe);
    return std::nullopt;
  }
  if (!value.is_number()) return ParamError{key, key + " must be a number."};
  const double v = value.get<double>();
  if (!std::isfinite(v)) return ParamError{key, key + " must be a finite number."};
  out = v;
  return std::nullopt;
}

ParsedJson parse_json_object(std::string_view text) {
  ParsedJson out;
  // Duplicate top-level keys would silently keep the last one: refuse them.
  std::set<std::string> seen;
  std::string duplicate;
  json::parser_callback_t cb = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::key && depth == 1) {
      const auto& k = parsed.get_ref<const std::string&>();
      if (!seen.insert(k).second && duplicate.empty()) duplicate = k;
    }
    return true;
  };
  out.value = json::parse(text.begin(), text.end(), cb, /*allow_exceptions=*/false);
  if (out.value.is_discarded()) {
    out.error = "The body is not valid JSON.";
  } else if (!out.value.is_object()) {
    out.error = "Expected a JSON object such as {\"chi\": 0.002}.";
  } else if (!duplicate.empty()) {
    out.error = "The key '" + duplicate + "' appears more than once.";
  }
  if (!out.error.empty()) out.value = json();
  return out;
}

std::vector<ParamError> set_from_json(const json& obj, Params& base,
                                      std::span<const std::string_view> extra_keys) {
  std::vector<ParamError> errors;
  if (!obj.is_object()) return {{"", "Expected a JSON object of parameters."}};
  Params p = base;
  // Rows that set other keys (chi) first: a per-channel key beside them wins.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& [key, value] : obj.items()) {
      if (is_extra(key, extra_keys) || apply_pass(key) != pass) continue;
      const ParamSpec* spec = find_param(key);
      if (spec == nullptr) {
        errors.push_back({key, "'" + key + "' is not a parameter (see GET /api/schema)."});
        continue;
      }
      double v = 0;
      if (auto e = value_from_json(*spec, value, v)) {
        errors.push_back(*e);
        continue;
      }
      spec->set(p, v);
    }
  }
  if (errors.empty()) base = p;
  return errors;
}

std::vector<ParamError> apply_json(const json& obj, Params& base,
                                   std::span<const std::string_view> extra_keys) {
  Params p = base;
  std::vector<ParamError> errors = set_from_json(obj, p, extra_keys);
  if (errors.empty()) errors = validate(p);
  if (errors.empty()) base = p;
  return errors;
}

std::vector<ParamError> overrides_from_json(const json& obj, Overrides& o, bool null_erases) {
  if (!obj.is_object()) return {{"", "Expected a JSON object of the comparison's parameters, such as {\"chi\": 0}."}};
  std::vector<ParamError> errors;
  Overrides next = o;
  for (const auto& [key, value] : obj.items()) {
    if (value.is_null() && null_erases) {
      next.erase(key);
      continue;
    }
    const ParamSpec* spec = find_param(key);
    double v = 0;
    if (spec == nullptr) {
      errors.push_back({key, "'" + key + "' is not a parameter (see GET /api/schema)."});
    } else if (auto e = value_from_json(*spec, value, v)) {
      errors.push_back(*e);
    } else if (auto refused = next.set(key, v)) {
      errors.push_back(*refused);
    }
  }
  if (errors.empty()) o = next;
  return errors;
}

json values_to_json(std::span<const ParamValue> values) {
  json j = json::object();
  Params p;
  for (const ParamValue& v : values) {
    v.spec->set(p, v.value);
    j[std::string(v.spec->key)] = param_to_json(p, *v.spec);
  }
  return j;
}

json overrides_to_json(const Overrides& o) { return values_to_json(o.items()); }

json param_to_json(const Params& p, const ParamSpec& spec) {
  if (spec.type == ParamType::kChoice) return param_value_text(p, spec);
  return spec.get(p);
}

// A key beyond the paper only when it is not at its default: the paper's
// runs write what they wrote before the link and the ships existed.
json params_to_json(const Params& p) {
  json j = json::object();
  static const Params defaults;
  for (const ParamSpec& spec : param_table()) {
    if (beyond_the_paper(spec.key) && spec.get(p) == spec.get(defaults)) continue;
    j[std::string(spec.key)] = param_to_json(p, spec);
  }
  return j;
}

json schema_to_json(const Params& defaults) {
  json rows = json::array();
  for (const ParamSpec& spec : param_table()) {
    json row = {{"key", spec.key},
                {"unit", spec.unit},
                {"description", spec.description},
                {"apply", spec.live ? "live" : "on-reset"}};
    if (is_link_key(spec.key)) row["group"] = "link";  // the dashboard's link panel
    if (spec.type == ParamType::kChoice) {
      row["type"] = "choice";
      row["choices"] = json::array();
      for (auto c : spec.choices) row["choices"].push_back(c);
      row["default"] = param_value_text(defaults, spec);
    } else {
      row["type"] = "number";
      row["min"] = spec.min;
      row["max"] = spec.max;
      row["step"] = spec.step;
      row["default"] = spec.get(defaults);
      if (!spec.sets.empty()) {
        row["sets"] = json::array();
        for (auto k : spec.sets) row["sets"].push_back(k);
      }
    }
    rows.push_back(std::move(row));
  }
  return {{"params", rows}};
}

json metrics_to_json(const Metrics& m) {
  json j;
  metrics_into(as_object(j), m);
  return j;
}

namespace {

// A metric's name, or per channel one name for each channel.
void expand_names(const MetricColumn& c, const std::function<void(std::string, std::size_t)>& each) {
  if (!c.per_channel) return each(std::string(c.name), 0);
  for (std::size_t ch = 0; ch < kMetricChannels.size(); ++ch) each(std::string(c.name) + "_" + std::string(kMetricChannels[ch].suffix), ch);
}

// The value of `c` at `channel` as JSON: a count as a whole number.
json metric_value(const MetricColumn& c, const Metrics& m, std::size_t channel) {
  const double v = c.value(m, channel);
  return c.whole ? json(static_cast<long long>(v)) : json(v);
}

// The summary's metric keys, made once: a stream event carries this object
// 30 times a second per client.
struct SummaryKey {
  const MetricColumn* column;
  std::size_t channel;
  std::string key;
};
const std::vector<SummaryKey>& summary_keys() {
  static const std::vector<SummaryKey> keys = [] {
    std::vector<SummaryKey> k;
    for (const MetricColumn& c : kMetricColumns) {
      if (c.in_summary) expand_names(c, [&](std::string name, std::size_t ch) { k.push_back({&c, ch, std::move(name)}); });
    }
    return k;
  }();
  return keys;
}

}  // namespace

// What each channel costs in bits (docs/MODEL.md, section 9) is among them:
// totals, per second over the run, and over its last second.
namespace {

// What a channel's link reports (docs/MODEL.md, section 14), in one table:
// the summary's "link" object and a sweep's link columns are built from it.
struct LinkStat {
  const char* name;
  json (*value)(const LinkStats&, double duration_s);
};
double per_sample(double sum, const LinkStats& l) { return l.samples > 0 ? sum / static_cast<double>(l.samples) : 0.0; }
const LinkStat kLinkStats[] = {
    {"sent", [](const LinkStats& l, double) { return json(l.sent); }},
    {"lost", [](const LinkStats& l, double) { return json(l.lost); }},
    {"not_sent_budget", [](const LinkStats& l, double) { return json(l.not_sent_budget); }},
    {"stale", [](const LinkStats& l, double) { return json(l.stale); }},
    {"delivered", [](const LinkStats& l, double) { return json(l.delivered); }},
    {"bits_sent", [](const LinkStats& l, double) { return json(l.bits_sent); }},
    {"bits_per_s", [](const LinkStats& l, double d) { return json(d > 0 ? static_cast<double>(l.bits_sent) / d : 0.0); }},
    {"mean_abs_gap", [](const LinkStats& l, double) { return json(per_sample(l.sum_abs_gap, l)); }},
    {"max_abs_gap", [](const LinkStats& l, double) { return json(l.max_abs_gap); }},
    {"mean_samples_since_agreed",
     [](const LinkStats& l, double) { return json(per_sample(static_cast<double>(l.sum_age), l)); }},
    {"max_samples_since_agreed", [](const LinkStats& l, double) { return json(l.max_age); }},
};

}  // namespace

json link_to_json(const Metrics& m) {
  json j = json::object();
  for (std::size_t c = 0; c < kMetricChannels.size(); ++c) {
    json& channel = j[std::string(kMetricChannels[c].suffix)];
    for (const LinkStat& s : kLinkStats) channel[s.name] = s.value(m.link_channels[c], m.duration_s);
  }
  return j;
}

// And, when the link is not ideal, what it did (docs/MODEL.md, section 14).
void metrics_into(json::object_t& o, const Metrics& m) {
  for (const SummaryKey& k : summary_keys()) slot(o, k.key) = metric_value(*k.column, m, k.channel);
  if (m.link) slot(o, "link") = link_to_json(m);
}

void append_json_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;
  out.append(buf, end);
  if (std::none_of(buf, end, [](char c) { return c == '.' || c == 'e'; })) out += ".0";
}

void append_json_number(std::string& out, long long v) {
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

void append_metrics_json(std::string& out, const Metrics& m) {
  // The summary's keys by name, and where "link" falls among them.
  static const std::vector<const SummaryKey*> sorted = [] {
    std::vector<const SummaryKey*> v;
    for (const SummaryKey& k : summary_keys()) v.push_back(&k);
    std::sort(v.begin(), v.end(), [](const SummaryKey* a, const SummaryKey* b) { return a->key < b->key; });
    return v;
  }();
  out += '{';
  bool link = m.link, first = true;
  for (const SummaryKey* k : sorted) {
    if (link && k->key > "link") {
      out.append(first ? "\"link\":" : ",\"link\":").append(link_to_json(m).dump());
      link = false;
      first = false;
    }
    out.append(first ? "\"" : ",\"").append(k->key).append("\":");
    const double v = k->column->value(m, k->channel);
    if (k->column->whole) append_json_number(out, static_cast<long long>(v));
    else append_json_number(out, v);
    first = false;
  }
  if (link) out.append(first ? "\"link\":" : ",\"link\":").append(link_to_json(m).dump());
  out += '}';
}

json metrics_table_to_json() {
  json rows = json::array();
  for (const MetricColumn& c : kMetricColumns) {
    json names = json::array();
    expand_names(c, [&](std::string name, std::size_t) { names.push_back(std::move(name)); });
    rows.push_back({{"name", c.name}, {"names", names}, {"unit", c.unit}, {"label", c.label}, {"whole", c.whole},
                    {"per_channel", c.per_channel}, {"summary", c.in_summary}, {"sweep", c.in_sweep},
                    {"comparison", c.in_comparison}, {"settled", c.settled}});
  }
  json channels = json::array();
  for (const MetricChannel& c : kMetricChannels) channels.push_back({{"suffix", c.suffix}, {"label", c.label}});
  return {{"columns", rows}, {"channels", channels}};
}

json sensitivity_to_json(const Params& p) {
  const TauSensitivity s = tau_sensitivity(p);
  return {{"tau_per_level_psi", s.tau_per_level_psi},
          {"tau_per_level_r", s.tau_per_level_r},
          {"sigma_per_level_psi", s.sigma_per_level_psi},
          {"tau_per_level_psi_via_observer", s.tau_per_level_psi_via_observer}};
}

json errors_to_json(const std::vector<ParamError>& errors) {
  json list = json::array();
  for (const auto& e : errors) list.push_back({{"key", e.key}, {"error", e.message}});
  json out = {{"error", errors.empty() ? "" : errors.front().message}, {"errors", list}};
  if (!errors.empty() && !errors.front().key.empty()) out["key"] = errors.front().key;
  return out;
}

json summary_to_json(const Params& p, const RunResult& r) {
  json j = metrics_to_json(r.metrics);
  j["steps"] = r.steps;
  j["diverged"] = r.status == RunStatus::kDiverged;
  if (r.status == RunStatus::kDiverged) j["reason"] = r.divergence_reason;
  const Lemma2 l2 = lemma2_constants();
  json P = json::array();
  for (const auto& row : l2.P) P.push_back(row);
  j["lemma2_P"] = P;
  j["lemma2_norm_PB"] = l2.norm_PB;
  j["sensitivity"] = sensitivity_to_json(p);
  j["params"] = params_to_json(p);
  return j;
}

json comparison_summary_to_json(const Params& main, const Overrides& o, const RunResult& r) {
  json j = summary_to_json(o.apply(main), r);
  j["overrides"] = overrides_to_json(o);
  return j;
}

json columns_to_json() {
  json rows = json::array();
  auto add = [&](const SampleColumn& c, bool link) {
    json row = {{"name", c.name}, {"unit", c.unit}, {"label", c.label}, {"description", c.description}, {"streamed", c.streamed}};
    if (link) row["link"] = true;  // in the CSV and the stream only when the link is on
    rows.push_back(std::move(row));
  };
  for (const SampleColumn& c : kSampleColumns) add(c, false);
  for (const SampleColumn& c : kLinkColumns) add(c, true);
  return rows;
}

json sample_to_json(const Sample& s, const Params& p) {
  json j = json::object();
  for (const SampleColumn& c : kSampleColumns) j[std::string(c.name)] = c.value(s, p);
  j["k"] = s.k;
  return j;
}

namespace {

void append_fields(std::string& out, const Sample& s, const Params& p, bool with_link) {
  bool first = true;
  for (const SampleColumn& c : kSampleColumns) {
    if (!first) out += ',';
    first = false;
    out += format_number(c.value(s, p));
  }
  if (!with_link) return;
  for (const SampleColumn& c : kLinkColumns) out.append(",").append(format_number(c.value(s, p)));
}

void append_names(std::string& out, std::string_view prefix, bool with_link) {
  for (const SampleColumn& c : kSampleColumns) {
    if (!out.empty()) out += ',';
    out.append(prefix).append(c.name);
  }
  if (!with_link) return;
  for (const SampleColumn& c : kLinkColumns) out.append(",").append(prefix).append(c.name);
}

}  // namespace

void append_csv_row(std::string& out, const Sample& s, const Params& p, bool with_link) {
  append_fields(out, s, p, with_link);
  out += '\n';
}

void append_csv_row(std::string& out, const Sample& s, const Params& p, const Sample* cmp, const Params& cmp_p,
                    bool with_link) {
  append_fields(out, s, p, with_link);
  out += ',';
  if (cmp != nullptr) {
    append_fields(out, *cmp, cmp_p, with_link);
  } else {  // the comparison has diverged: empty fields
    out.append(kSampleColumns.size() - 1 + (with_link ? kLinkColumns.size() : 0), ',');
  }
  out += '\n';
}

std::string csv_header(bool with_comparison, bool with_link) {
  std::string h;
  append_names(h, "", with_link);
  if (with_comparison) append_names(h, kComparisonPrefix, with_link);
  return h + '\n';
}

std::optional<ParamError> axis_from_json(const json& obj, SweepAxis& out) {
  const ParamError shape{"axes", "each axis is {\"key\": a parameter, \"start\": a number, \"stop\": a number, "
                                 "\"count\": a whole number, \"spacing\": \"linear\" or \"log\" (optional)}."};
  if (!obj.is_object()) return shape;
  SweepAxis a;
  for (const auto& [k, v] : obj.items()) {
    if (k == "key" && v.is_string()) {
      a.spec = find_param(v.get_ref<const std::string&>());
      if (a.spec == nullptr) return ParamError{"axes", "'" + v.get<std::string>() + "' is not a parameter."};
    } else if ((k == "start" || k == "stop") && v.is_number()) {
      (k == "start" ? a.start : a.stop) = v.get<double>();
    } else if (k == "count" && v.is_number_integer()) {
      a.count = v.get<long long>();
    } else if (k == "spacing" && v.is_string() && (v == "linear" || v == "log")) {
      a.spacing = v == "log" ? Spacing::kLog : Spacing::kLinear;
    } else {
      return shape;
    }
  }
  if (a.spec == nullptr || !obj.contains("start") || !obj.contains("stop") || !obj.contains("count")) return shape;
  if (auto e = check_axis(a)) return ParamError{"axes", e->message};
  out = a;
  return std::nullopt;
}

std::vector<std::string> sweep_columns(std::span<const std::string_view> keys, bool with_comparison, bool with_link) {
  std::vector<std::string> cols(keys.begin(), keys.end());
  for (const std::string_view prefix : {std::string_view(), kComparisonPrefix}) {
    if (!prefix.empty() && !with_comparison) break;
    for (const MetricColumn& c : kMetricColumns) {
      if (c.in_sweep) expand_names(c, [&](std::string name, std::size_t) { cols.push_back(std::string(prefix) + name); });
    }
    if (!with_link) continue;
    for (const LinkStat& s : kLinkStats) {
      for (const MetricChannel& ch : kMetricChannels) {
        cols.push_back(std::string(prefix) + "link_" + s.name + "_" + std::string(ch.suffix));
      }
    }
  }
  return cols;
}

namespace {

// The sweep cells of one run, in the table's order.
void add_sweep_cells(json& row, const RunResult& r, bool with_link) {
  for (const MetricColumn& c : kMetricColumns) {
    if (!c.in_sweep) continue;
    switch (c.source) {
      case MetricSource::kSteps: row.push_back(r.steps); break;
      case MetricSource::kDiverged: row.push_back(r.status == RunStatus::kDiverged); break;
      case MetricSource::kReason: row.push_back(r.divergence_reason); break;
      case MetricSource::kMetrics:
        expand_names(c, [&](const std::string&, std::size_t ch) { row.push_back(metric_value(c, r.metrics, ch)); });
        break;
    }
  }
  if (!with_link) return;
  // An ideal link (a run of the sweep without one) counts zeros.
  for (const LinkStat& s : kLinkStats) {
    for (std::size_t ch = 0; ch < kMetricChannels.size(); ++ch) {
      row.push_back(s.value(r.metrics.link ? r.metrics.link_channels[ch] : LinkStats{}, r.metrics.duration_s));
    }
  }
}

}  // namespace

json sweep_row(std::span<const double> values, const RunResult& r, const RunResult* cmp, bool with_link) {
  json row = json::array();
  for (double v : values) row.push_back(v);
  add_sweep_cells(row, r, with_link);
  if (cmp != nullptr) add_sweep_cells(row, *cmp, with_link);
  return row;
}

std::string sweep_header(std::span<const std::string_view> keys, bool with_comparison, bool with_link) {
  std::string h;
  for (const std::string& c : sweep_columns(keys, with_comparison, with_link)) h.append(h.empty() ? "" : ",").append(c);
  return h + '\n';
}

void append_sweep_csv_row(std::string& out, const json& row) {
  bool first = true;
  for (const json& cell : row) {
    if (!first) out += ',';
    first = false;
    if (cell.is_boolean()) {
      out += cell.get<bool>() ? "true" : "false";
    } else if (cell.is_string()) {
      out.append("\"").append(cell.get_ref<const std::string&>()).append("\"");
    } else if (cell.is_number_integer()) {
      out += std::to_string(cell.get<long long>());
    } else {
      out += format_number(cell.get<double>());
    }
  }
  out += '\n';
}

namespace {

json angle_json(const render::Angle& a) {
  if (a.binding == render::Binding::kNone) return a.offset;
  return {{"binding", render::binding_name(a.binding)}, {"scale", a.scale}, {"offset", a.offset}};
}

json rgba_json(const render::Rgba& c) { return {c.r, c.g, c.b, c.a}; }

}  // namespace

json picture_to_json() {
  const render::Picture& pic = render::ship_picture();
  json colors = json::object();
  for (const auto& c : pic.colors) colors[std::string(c.name)] = rgba_json(c.rgba);
  json frames = json::array();
  for (const render::Frame& f : pic.frames) {
    json j = {{"name", f.name}};
    if (f.parent < 0) {
      j["origin"] = {f.ox_w, f.oy_h, f.ox_s, f.oy_s};
    } else {
      j["parent"] = pic.frames[static_cast<std::size_t>(f.parent)].name;
      j["at"] = f.at;
      j["rotate"] = angle_json(f.rotate);
    }
    frames.push_back(std::move(j));
  }
  json elements = json::array();
  for (const render::Element& e : pic.elements) {
    json j = {{"kind", render::shape_name(e.kind)},
              {"frame", pic.frames[static_cast<std::size_t>(e.frame)].name},
              {"color", pic.colors[static_cast<std::size_t>(e.color)].name}};
    if (e.color_saturated >= 0) j["color_saturated"] = pic.colors[static_cast<std::size_t>(e.color_saturated)].name;
    if (e.show != render::Show::kAlways) j["show"] = render::show_name(e.show);
    if (e.mirror) j["mirror"] = true;
    if (!e.points.empty()) j["points"] = e.points;
    switch (e.kind) {
      case render::ShapeKind::kPolygon: break;
      case render::ShapeKind::kLine: j["width"] = e.width; break;
      case render::ShapeKind::kArc:
        j["r0"] = e.r0;
        j["r1"] = e.r1;
        j["a0"] = angle_json(e.a0);
        j["a1"] = angle_json(e.a1);
        break;
      case render::ShapeKind::kDisk: j["radius"] = e.radius; break;
      case render::ShapeKind::kTrail:
        j["r0"] = e.r0;
        j["radius"] = e.radius;
        j["alpha0"] = e.alpha0;
        j["alpha1"] = e.alpha1;
        break;
      case render::ShapeKind::kGaugeTicks:
        j["r0"] = e.r0;
        j["spacing"] = e.spacing;
        j["len0"] = e.len0;
        j["len1"] = e.len1;
        j["width"] = e.width;
        break;
      case render::ShapeKind::kBar:
        j["r0"] = e.r0;
        j["width"] = e.width;
        j["value"] = angle_json(e.a0);
        break;
    }
    elements.push_back(std::move(j));
  }
  return {{"background", rgba_json(pic.background)}, {"colors", colors}, {"frames", frames}, {"elements", elements}};
}

std::vector<ParamError> scene_from_json(const json& obj, render::Scene& out) {
  if (!obj.is_object()) return {{"", "Expected a JSON object describing the scene."}};
  render::Scene sc = out;
  std::vector<ParamError> errors;
  const std::pair<const char*, double render::Scene::*> numbers[] = {
      {"psi", &render::Scene::psi_deg},
      {"psi_d", &render::Scene::psi_d_deg},
      {"rudder", &render::Scene::rudder_deg},
      {"rudder_command", &render::Scene::rudder_command_deg},
      {"rudder_limit", &render::Scene::rudder_limit_deg},
      {"r", &render::Scene::r_deg_s}};
  auto finite_number = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  for (const auto& [key, value] : obj.items()) {
    bool known = false;
    for (const auto& [name, member] : numbers) {
      if (key != name) continue;
      known = true;
      if (finite_number(value)) {
        sc.*member = value.get<double>();
      } else {
        errors.push_back({key, key + " must be a finite number."});
      }
    }
    if (key == "trail") {
      known = true;
      sc.trail_psi_deg.clear();
      if (!value.is_array() || value.size() > 1000) {
        errors.push_back({key, "trail must be an array of at most 1000 headings."});
      } else {
        for (const json& v : value) {
          if (!finite_number(v)) {
            errors.push_back({key, "every trail heading must be a finite number."});
            break;
          }
          sc.trail_psi_deg.push_back(v.get<double>());
        }
      }
    }
    if (key == "ghost") {  // the comparison ship: {"psi": ..., "rudder": ...}
      known = true;
      const bool ok = value.is_object() && value.size() == 2 && value.contains("psi") && value.contains("rudder") &&
                      finite_number(value["psi"]) && finite_number(value["rudder"]);
      if (ok) {
        sc.ghost = true;
        sc.ghost_psi_deg = value["psi"].get<double>();
        sc.ghost_rudder_deg = value["rudder"].get<double>();
      } else {
        errors.push_back({key, "ghost must be an object with exactly the finite numbers psi and rudder."});
      }
    }
    if (!known) {
      errors.push_back({key, "'" + key + "' is not a scene key (psi, psi_d, rudder, rudder_command, rudder_limit, r, trail, ghost)."});
    }
  }
  if (errors.empty()) out = std::move(sc);
  return errors;
}

}  // namespace usv::io
