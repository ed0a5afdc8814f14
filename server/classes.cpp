#include "server/classes.hpp"

#include <algorithm>
#include <cstdint>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "server/ids.hpp"
#include "server/journal.hpp"
#include "server/requests.hpp"
#include "server/service.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using nlohmann::json;

// Join codes: letters and digits that are not read as one another (no 0/O, 1/I/L).
constexpr std::string_view kCodeAlphabet = "ABCDEFGHJKMNPQRSTUVWXYZ23456789";

std::string new_code() {
  const std::string hex = random_hex(16);
  std::string code;
  for (std::size_t i = 0; i < kJoinCodeLength; ++i) {
    const unsigned v = static_cast<unsigned>(std::stoul(hex.substr(i * 4, 4), nullptr, 16));
    code += kCodeAlphabet[v % kCodeAlphabet.size()];
  }
  return code;
}

Error not_kept(const std::string& what, const std::string& why) {
  return Error::of(ErrorKind::kBusy, what + ": the server could not keep it in its journal (" + why +
                                         "). Nothing changed. Try again later.");
}

std::int64_t ms_of(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
}

const char* const kModeNames[] = {"free", "follow"};

}  // namespace

const char* class_mode_name(ClassMode m) { return kModeNames[static_cast<int>(m)]; }

Classes::Classes(Service& service, Journal* journal, ClassOptions options)
    : service_(service), journal_(journal), options_(options) {}

std::size_t Classes::size() const {
  std::lock_guard lock(m_);
  return classes_.size();
}

std::optional<Error> Classes::keep(const Class& c) {
  if (journal_ == nullptr) return std::nullopt;
  json doc = {{"id", c.id},           {"code", c.code},   {"token_hash", c.token_hash},
              {"title", c.title},     {"study", c.study}, {"mode", class_mode_name(c.mode)},
              {"setup", io::experiment_to_json(c.setup)}, {"pushed", c.pushed},
              {"challenge", c.challenge ? io::challenge_to_json(*c.challenge) : json(nullptr)},
              {"spotlight", c.spotlight}, {"created_ms", ms_of(c.created)}};
  if (auto why = journal_->put_class(c.id, 0, doc.dump())) return not_kept("The class was not changed", *why);
  return std::nullopt;
}

bool Classes::allow_join(const std::string& client, double cost, Clock::time_point now) {
  std::lock_guard lock(m_);
  if (joins_.size() > 10000) {  // forget the clients whose bucket is full again
    std::erase_if(joins_, [&](const auto& kv) {
      return kv.second.tokens + std::chrono::duration<double>(now - kv.second.at).count() * options_.join_per_s >= options_.join_burst;
    });
  }
  auto [it, fresh] = joins_.try_emplace(client, Bucket{options_.join_burst, now});
  Bucket& b = it->second;
  if (!fresh) {
    b.tokens = std::min(options_.join_burst, b.tokens + std::chrono::duration<double>(now - b.at).count() * options_.join_per_s);
    b.at = now;
  }
  if (b.tokens < cost) return false;
  b.tokens -= cost;
  return true;
}

Outcome<CreatedClass> Classes::create(NewClass r) {
  auto c = std::make_shared<Class>();
  c->title = std::move(r.title);
  c->study = std::move(r.study);
  c->mode = r.mode;
  c->setup = std::move(r.setup);
  if (c->setup.title.empty()) c->setup.title = c->title;
  c->challenge = std::move(r.challenge);
  if (!c->challenge) c->challenge = c->setup.challenge;  // a lesson's own
  c->created = std::chrono::system_clock::now();
  const std::string token = random_hex(16);
  c->token_hash = token_hash(token);
  {
    std::lock_guard lock(m_);
    if (classes_.size() >= options_.max_classes) {
      return Error::of(ErrorKind::kBusy, "The server already has its maximum of " + std::to_string(options_.max_classes) +
                                             " classes; end one first.");
    }
    do c->id = random_id(server_id_prefix(service_.options().server_id));
    while (classes_.contains(c->id));
    do c->code = new_code();
    while (codes_.contains(c->code));
    if (auto e = keep(*c)) return *e;
    classes_[c->id] = c;
    codes_[c->code] = c->id;
  }
  std::lock_guard lock(c->m);
  return CreatedClass{view_of(*c), token};
}

Outcome<std::shared_ptr<Classes::Class>> Classes::find(const std::string& id, const std::string& token) const {
  std::shared_ptr<Class> c;
  {
    std::lock_guard lock(m_);
    const auto it = classes_.find(id);
    if (it == classes_.end()) return Error::of(ErrorKind::kNotFound, "No class with id '" + id + "'.");
    c = it->second;
  }
  if (token.empty()) return Error::of(ErrorKind::kUnauthorized, "Only the class's teacher can do this: it needs the token that the class's creation answered.");
  if (!same_token(token_hash(token), c->token_hash)) return Error::of(ErrorKind::kForbidden, "That is not this class's token.");
  return c;
}

std::vector<Authorized> Classes::sessions_of(const Class& c) const {
  std::vector<Authorized> out;
  for (const Student& s : c.students) {
    if (auto session = service_.manager().find(s.session)) out.push_back(Authorized(std::move(session)));
  }
  return out;
}

Params Classes::params_of(const Class& c) {
  Params p = c.setup.params;
  io::apply_json(c.pushed, p);  // each was checked against them when pushed
  return p;
}

ClassView Classes::student_view(const Class& c, const std::string& session_id) const {
  ClassView v{.id = c.id, .code = "", .title = c.title, .study = c.study, .mode = c.mode, .params = {},
              .challenge = c.challenge, .spotlight = "", .students = {}, .met = std::nullopt};
  if (c.challenge) {
    if (const auto s = service_.manager().find(session_id)) v.met = challenge_met(*c.challenge, s->tile(nullptr).metrics);
  }
  return v;
}

ClassView Classes::view_of(const Class& c, bool with_requested) const {
  ClassView v{.id = c.id, .code = c.code, .title = c.title, .study = c.study, .mode = c.mode, .params = params_of(c),
              .challenge = c.challenge, .spotlight = c.spotlight, .students = {}, .met = std::nullopt};
  const ParamSpec* study = find_param(c.study);
  v.students.reserve(c.students.size());
  for (const Student& s : c.students) {
    StudentTile t;
    t.id = s.id;
    t.name = s.name;
    t.session = s.session;
    if (auto session = service_.manager().find(s.session)) {
      t.present = true;
      t.run = session->tile(study);
      t.met = c.challenge && challenge_met(*c.challenge, t.run.metrics);
      if (with_requested) t.requested = session->requested();
    }
    v.students.push_back(std::move(t));
  }
  return v;
}

Outcome<Joined> Classes::join(const JoinRequest& r, const std::string& client, Clock::time_point now) {
  static const std::string kTooMany = "Too many join attempts from this address: wait a few seconds and try again.";
  if (!allow_join(client, 1, now)) return Error::of(ErrorKind::kClientLimit, kTooMany);
  std::shared_ptr<Class> c;
  {
    std::lock_guard lock(m_);
    const auto code = codes_.find(r.code);
    if (code != codes_.end()) c = classes_.at(code->second);
  }
  if (!c) {
    allow_join(client, kWrongCodeCost - 1, now);  // guessing codes costs more
    return Error::of(ErrorKind::kNotFound, "No class has the code '" + r.code + "': check it with your teacher.");
  }
  std::lock_guard lock(c->m);
  const std::string name = r.name.empty() ? "Student " + std::to_string(c->students.size() + 1) : r.name;
  NewSession ns{.label = std::string("class ").append(c->id).append(": ").append(name.substr(0, kMaxLabel - 24)),
                .params = c->setup.params, .compare = c->setup.compare, .experiment = std::nullopt};
  if (!c->setup.events.empty()) ns.experiment = c->setup;
  auto created = service_.create_session(std::move(ns), now);
  if (!created) return created.error();
  std::shared_ptr<Session> s = *created;
  const Authorized a(s);
  // What the teacher pushed and spotlighted before this student came.
  if (!c->pushed.empty()) service_.patch_params(a, params_edit(c->pushed));
  Student st{.id = std::string("s").append(std::to_string(c->students.size() + 1)), .name = name, .session = s->id(),
             .joined = std::chrono::system_clock::now()};
  if (journal_ != nullptr) {
    const json doc = {{"id", st.id}, {"name", st.name}, {"session", st.session}, {"joined_ms", ms_of(st.joined)}};
    if (auto why = journal_->put_class(c->id, static_cast<long long>(c->students.size()) + 1, doc.dump())) {
      service_.delete_session(a);
      return not_kept("You did not join", *why);
    }
  }
  c->students.push_back(st);
  {
    std::lock_guard m(m_);
    session_class_[s->id()] = c->id;
  }
  if (!c->spotlight.empty()) apply_spotlight(*c);
  return Joined{.session = s, .student = st.id, .name = name, .student_view = student_view(*c, s->id()),
                .token = c->mode == ClassMode::kFree ? s->token() : ""};
}

Outcome<ClassView> Classes::of_session(const std::string& session_id) const {
  std::shared_ptr<Class> c;
  {
    std::lock_guard lock(m_);
    const auto it = session_class_.find(session_id);
    if (it != session_class_.end()) {
      if (const auto cl = classes_.find(it->second); cl != classes_.end()) c = cl->second;
    }
  }
  if (!c) return Error::of(ErrorKind::kNotFound, "This session is in no class.");
  std::lock_guard lock(c->m);
  return student_view(*c, session_id);
}

Outcome<ClassView> Classes::view(const std::string& id, const std::string& token, bool with_requested) const {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  return view_of(**c, with_requested);
}

Outcome<ClassView> Classes::control(const std::string& id, const std::string& token, const ControlRequest& r,
                                    Clock::time_point now) {
  auto c = find(id, token);
  if (!c) return c.error();
  if (r.time_scale && !time_scale_ok(*r.time_scale)) {
    return Error::invalid("time_scale must be from " + format_number(kMinTimeScale) + " to " + format_number(kMaxTimeScale) + ".",
                          "time_scale");
  }
  std::lock_guard lock((*c)->m);
  for (const Authorized& a : sessions_of(**c)) service_.control(a, r, now);
  return view_of(**c);
}

Outcome<ClassView> Classes::push(const std::string& id, const std::string& token, const json& values) {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  Class& cl = **c;
  // Checked against the class's setup first: a setting that cannot run there changes nothing.
  Params p = params_of(cl);
  if (auto e = parameter_error(io::apply_json(values, p))) return *e;
  json pushed = cl.pushed;
  for (const auto& [key, value] : values.items()) pushed[key] = value;
  std::swap(pushed, cl.pushed);
  if (auto e = keep(cl)) {
    std::swap(pushed, cl.pushed);
    return *e;
  }
  const ParamsEdit edit = params_edit(values);
  for (const Authorized& a : sessions_of(cl)) service_.patch_params(a, edit);
  return view_of(cl);
}

Outcome<ClassView> Classes::note(const std::string& id, const std::string& token, const NoteRequest& r, Clock::time_point now) {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  for (const Authorized& a : sessions_of(**c)) service_.add_note(a, r, now);
  return view_of(**c);
}

Outcome<ClassView> Classes::set_challenge(const std::string& id, const std::string& token, std::optional<Challenge> ch) {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  std::swap((*c)->challenge, ch);
  if (auto e = keep(**c)) {
    std::swap((*c)->challenge, ch);
    return *e;
  }
  return view_of(**c);
}

void Classes::apply_spotlight(const Class& c) const {
  const auto it = std::find_if(c.students.begin(), c.students.end(), [&](const Student& s) { return s.id == c.spotlight; });
  if (it == c.students.end()) return;
  const auto shown = service_.manager().find(it->session);
  if (!shown) return;
  const Params target = shown->requested();
  for (const Authorized& a : sessions_of(c)) {
    if (a.session().id() == it->session) continue;
    // The spotlit run's setting as overrides of this student's own.
    Overrides o;
    for (const ParamValue& v : changed_values(a.session().requested(), target)) {
      if (!shared_with_comparison(*v.spec)) o.set(v.spec->key, v.value);
    }
    service_.set_comparison(a, o);
  }
}

Outcome<ClassView> Classes::spotlight(const std::string& id, const std::string& token, const std::string& student) {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  Class& cl = **c;
  if (!student.empty() && std::none_of(cl.students.begin(), cl.students.end(), [&](const Student& s) { return s.id == student; })) {
    return Error::of(ErrorKind::kNotFound, "No student '" + student + "' in this class.");
  }
  std::string before = cl.spotlight;
  cl.spotlight = student;
  if (auto e = keep(cl)) {
    cl.spotlight = std::move(before);
    return *e;
  }
  if (student.empty()) {
    for (const Authorized& a : sessions_of(cl)) service_.clear_comparison(a);
  } else {
    apply_spotlight(cl);
  }
  return view_of(cl);
}

Outcome<Done> Classes::end(const std::string& id, const std::string& token) {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  for (const Authorized& a : sessions_of(**c)) service_.delete_session(a);
  if (journal_ != nullptr) journal_->remove_class(id);
  std::lock_guard m(m_);
  for (const Student& s : (*c)->students) session_class_.erase(s.session);
  codes_.erase((*c)->code);
  classes_.erase(id);
  return Done{};
}

Outcome<std::vector<Classes::StudentExperiment>> Classes::experiments(const std::string& id, const std::string& token) const {
  auto c = find(id, token);
  if (!c) return c.error();
  std::lock_guard lock((*c)->m);
  std::vector<StudentExperiment> out;
  for (const Student& s : (*c)->students) {
    auto x = service_.experiment(s.session);
    if (x) out.push_back({s.id, s.name, std::move(*x)});
  }
  return out;
}

std::size_t Classes::restore(std::vector<std::string>& notes) {
  if (journal_ == nullptr) return 0;
  for (const JournaledClass& j : journal_->load_classes()) {
    auto c = std::make_shared<Class>();
    for (const auto& [seq, body] : j.records) {
      if (seq != static_cast<long long>(c->students.size()) + (c->id.empty() ? 0 : 1)) {
        notes.push_back("class " + j.id + ": its record " + std::to_string(seq) + " is out of order: " +
                        (c->id.empty() ? "not restored" : "the students from there on are dropped"));
        break;
      }
      io::ParsedJson doc = io::parse_json_object(body);
      const json& d = doc.value;
      try {
        if (!doc.error.empty()) throw std::runtime_error(doc.error);
        if (seq == 0) {
          c->id = d.at("id");
          c->code = d.at("code");
          c->token_hash = d.at("token_hash");
          c->title = d.at("title");
          c->study = d.at("study");
          c->mode = d.at("mode") == "follow" ? ClassMode::kFollow : ClassMode::kFree;
          if (!io::experiment_from_json(d.at("setup"), c->setup).empty()) throw std::runtime_error("its setup is invalid");
          c->pushed = d.at("pushed");
          if (!d.at("challenge").is_null()) {
            c->challenge.emplace();
            if (auto why = io::challenge_from_json(d.at("challenge"), *c->challenge)) throw std::runtime_error(why->message);
          }
          c->spotlight = d.at("spotlight");
          c->created = std::chrono::system_clock::time_point(std::chrono::milliseconds(d.at("created_ms").get<std::int64_t>()));
        } else {
          c->students.push_back({.id = d.at("id"), .name = d.at("name"), .session = d.at("session"),
                                 .joined = std::chrono::system_clock::time_point(
                                     std::chrono::milliseconds(d.at("joined_ms").get<std::int64_t>()))});
        }
      } catch (const std::exception& e) {
        notes.push_back("class " + j.id + ": its record " + std::to_string(seq) + " is unreadable (" + e.what() +
                        (seq == 0 ? "): not restored" : "): the students from there on are dropped"));
        if (seq == 0) c->id.clear();
        break;
      }
    }
    if (c->id.empty()) {
      journal_->remove_class(j.id);
      continue;
    }
    std::lock_guard lock(m_);
    for (const Student& s : c->students) session_class_[s.session] = c->id;
    codes_[c->code] = c->id;
    classes_[c->id] = std::move(c);
  }
  return classes_.size();
}

}  // namespace usv::server
