// The JSON the API answers with: sessions, stream events and the schema.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "server/archive.hpp"
#include "server/batch.hpp"
#include "server/classes.hpp"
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

// A stream's event text, "id: <position>\ndata: <stream_event_json>\n\n",
// written straight as text into `out` (replacing what it held; sized once
// for an event as large as the stream's last, so that an event costs one
// allocation, the text's own):
// the same keys in the same order as stream_event_json's dump, every number
// the same double (std::to_chars's shortest text), without a JSON value a
// number or a key (what 1,000 streams at 30 events/s spent most of their
// time in). The session's id and label and the latest note, which seldom
// change, are escaped once and kept.
class StreamEventWriter {
 public:
  const std::string& write(std::string& out, const std::string& id, const std::string& label, const StreamBatch& b);

 private:
  std::size_t last_size_ = 0;
  std::string id_, label_, id_json_, label_json_;  // as given, and as JSON strings
  long long note_index_ = -1;
  std::string note_json_;
};

// A sweep job: id, status, runs done of total, its columns and axes, and the
// rows from rows_from on.
json sweep_json(const SweepJobView& v);

// GET /api/schema: the parameter table (with the server's defaults), the
// sample columns, the time-scale range, the stream caps, the comparison's
// columns, the paper's setting and the batch limits, and what the ship
// picture needs (its shapes, the default rudder range, the trail).
// Classes (server/classes.hpp): the teacher's view of a class
// (`with_students`: every tile); what a student's page shows of its class.
json class_json(const ClassView& v, bool with_students);
// class_json(v, true) as text (what GET /api/classes/{id} answers, twice a
// second a teacher): the tiles written straight as text.
std::string class_view_text(const ClassView& v);
json student_class_json(const ClassView& v);
// The class's results, a row a student: who, the setting (the studied key and
// every key some student's run differs from the class's setup in) and the
// metrics; names quoted so that a spreadsheet reads them as text.
std::string class_results_csv(const ClassView& v);
// Every student's experiment as a file of the class's archive (s1-Ada.json:
// the id, then the name's letters and digits), with students.json, the
// index of who is in which file, first.
std::vector<ArchiveFile> class_archive_files(const std::vector<Classes::StudentExperiment>& xs);

json schema_json(const Params& defaults, const BatchOptions& batch_limits = {});

}  // namespace usv::server
