// The JSON the API answers with: sessions, stream events and the schema.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "server/batch.hpp"
#include "server/session.hpp"

namespace usv::server {

using nlohmann::json;

// What every stream event and control answer starts from: id, label, status
// (and why it diverged), params_version, time_scale, t.
json status_json(const std::string& id, const std::string& label, const SessionStatusView& v);
// status_json plus the params in force and the on-reset keys still pending.
json state_json(const SessionView& v);
json summary_json(const SessionView& v);  // a row of GET /api/sessions
json detail_json(const SessionView& v);   // GET /api/sessions/{id}
// status_json plus the rows (columns of the streamed samples), the metrics,
// the lag, and the samples skipped.
json stream_event_json(const std::string& id, const std::string& label, const StreamBatch& b);

// A stream's event text, "data: <stream_event_json>\n\n", written over the
// document of the stream's previous event: the keys, arrays and strings
// already there are reused, so that an event costs almost no allocations
// (what 1,000 streams at 30 events/s spent most of their time in).
class StreamEventWriter {
 public:
  const std::string& write(const std::string& id, const std::string& label, const StreamBatch& b);

 private:
  json doc_;
  std::string text_;
};

// A sweep job: id, status, runs done of total, its columns and axes, and the
// rows from rows_from on.
json sweep_json(const SweepJobView& v);

// GET /api/schema: the parameter table (with the server's defaults), the
// sample columns, the time-scale range, the stream caps, the comparison's
// columns, the paper's setting and the batch limits, and what the ship
// picture needs (its shapes, the default rudder range, the trail).
json schema_json(const Params& defaults, const BatchOptions& batch_limits = {});

}  // namespace usv::server
