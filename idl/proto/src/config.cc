#include "cemrrl/idl/config.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/stubs/strutil.h>
#include <google/protobuf/text_format.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <vector>

#include "config_internal.h"

namespace cemrrl::idl {

namespace pb = google::protobuf;

namespace {

// Keeps the first error only: later ones are usually consequences of it.
class FirstErrorCollector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (has_error) return;
    has_error = true;
    this->line = line;
    this->column = column;
    this->message = message;
  }
  bool has_error = false;
  int line = 0, column = 0;
  std::string message;
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string> SplitComma(std::string_view s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    const size_t end = comma == std::string_view::npos ? s.size() : comma;
    out.emplace_back(Trim(s.substr(start, end - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// Parses one value into `field` of `msg` (adds an element when repeated).
bool ParseValue(const std::string& value, const pb::FieldDescriptor* field, pb::Message* msg) {
  std::string text = value;
  if (field->type() == pb::FieldDescriptor::TYPE_STRING && (text.empty() || text[0] != '"')) {
    // Bare strings are the common case on a command line: quote them for the parser.
    std::string quoted(1, '"');
    quoted.append(pb::CEscape(text)).push_back('"');
    text.swap(quoted);
  }
  FirstErrorCollector errors;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  return parser.ParseFieldValueFromString(text, field, msg);
}

void FillIfEmpty(pb::RepeatedField<int32_t>* f, std::initializer_list<int32_t> values) {
  if (f->empty()) f->Add(values.begin(), values.end());
}

std::string EnumValueNames(const pb::EnumDescriptor* e) {
  std::string out;
  for (int i = 0; i < e->value_count(); ++i) out += (i ? ", " : "") + e->value(i)->name();
  return out;
}

// The enum field at dotted `path` from RunConfig, or null.
const pb::EnumDescriptor* EnumAtPath(std::string_view path) {
  const pb::Descriptor* d = RunConfig::descriptor();
  while (d != nullptr) {
    const size_t dot = path.find('.');
    const pb::FieldDescriptor* f = d->FindFieldByName(std::string(path.substr(0, dot)));
    if (f == nullptr) return nullptr;
    if (dot == std::string_view::npos) return f->enum_type();
    d = f->message_type();
    path = path.substr(dot + 1);
  }
  return nullptr;
}

constexpr std::string_view kScenarioParamPrefix = "scenario.";

bool IsScenarioParamOverride(std::string_view assignment) {
  std::string_view a = Trim(assignment);
  if (a.substr(0, 5) == "--set") a = Trim(a.substr(5));
  return a.substr(0, kScenarioParamPrefix.size()) == kScenarioParamPrefix;
}

// "name(a=1,b=2)" with key=value replacing an existing `key` or appended. A malformed string
// is left for the scenario parser to report, so only the happy path is handled here.
std::string SetScenarioParam(const std::string& spec, const std::string& key,
                             const std::string& value) {
  const size_t open = spec.find('(');
  const size_t close = spec.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) {
    return std::string(Trim(spec)) + "(" + key + "=" + value + ")";
  }
  std::vector<std::string> items;
  bool replaced = false;
  for (std::string& item : SplitComma(std::string_view(spec).substr(open + 1, close - open - 1))) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (Trim(std::string_view(item).substr(0, eq)) == key) {
      item = key + "=" + value;
      replaced = true;
    }
    items.push_back(item);
  }
  if (!replaced) items.push_back(key + "=" + value);
  std::string body;
  for (const std::string& item : items) body += (body.empty() ? "" : ",") + item;
  return spec.substr(0, open + 1) + body + spec.substr(close);
}

}  // namespace

Status ApplyOverride(RunConfig* config, std::string_view assignment) {
  std::string_view a = Trim(assignment);
  if (a.substr(0, 5) == "--set") a = Trim(a.substr(5));
  const std::string shown = "--set " + std::string(a);
  const size_t eq = a.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return InvalidArgument(shown + ": expected FIELD.PATH=VALUE");
  }
  const std::string path(Trim(a.substr(0, eq)));
  const std::string value(Trim(a.substr(eq + 1)));
  if (path.substr(0, kScenarioParamPrefix.size()) == kScenarioParamPrefix) {
    const std::string key = path.substr(kScenarioParamPrefix.size());
    if (key.empty() || value.empty() || key.find_first_of("(),= ") != std::string::npos ||
        value.find_first_of("(),") != std::string::npos) {
      return InvalidArgument(shown + ": expected scenario.PARAMETER=VALUE (see `cemrrl "
                             "scenarios`)");
    }
    config->set_scenario(SetScenarioParam(config->scenario(), key, value));
    return OkStatus();
  }
  pb::Message* msg = config;
  std::string_view rest = path;
  while (true) {
    const size_t dot = rest.find('.');
    const std::string name(rest.substr(0, dot));
    const pb::FieldDescriptor* field = msg->GetDescriptor()->FindFieldByName(name);
    if (field == nullptr) {
      return InvalidArgument(shown + ": no field \"" + name + "\" in " +
                             msg->GetDescriptor()->name() + " (field path " + path + ")");
    }
    const bool is_message = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    if (dot != std::string_view::npos) {
      if (!is_message || field->is_repeated()) {
        return InvalidArgument(shown + ": \"" + name + "\" is not a message (field path " +
                               path + ")");
      }
      msg = msg->GetReflection()->MutableMessage(msg, field);
      rest = rest.substr(dot + 1);
      continue;
    }
    if (is_message) {
      return InvalidArgument(shown + ": \"" + name + "\" is a message; set one of its fields" +
                             " (field path " + path + ")");
    }
    if (field->is_repeated()) msg->GetReflection()->ClearField(msg, field);
    const std::vector<std::string> items =
        field->is_repeated() ? SplitComma(value) : std::vector<std::string>{value};
    for (const std::string& item : items) {
      if (!ParseValue(item, field, msg)) {
        const std::string valid =
            field->enum_type() ? "; valid: " + EnumValueNames(field->enum_type()) : "";
        return InvalidArgument(shown + ": bad value \"" + item + "\" for " +
                               field->type_name() + " field (field path " + path + ")" + valid);
      }
    }
    return OkStatus();
  }
}

// Sets a field of `msg` only when the file and the overrides left it unset.
#define CEMRRL_PRESET(msg, field, value) \
  if (!(msg)->has_##field()) (msg)->set_##field(value)

void ApplyProfileDefaults(RunConfig* config) {
  proto::NetworkConfig* n = config->mutable_networks();
  FillIfEmpty(config->mutable_eval()->mutable_humans(), {5, 7, 9});
  FillIfEmpty(n->mutable_actor_hidden(), {256, 256});
  FillIfEmpty(n->mutable_critic_hidden(), {256, 256});
  if (config->profile() == RunConfig::PAPER) {
    FillIfEmpty(n->mutable_rnd_hidden(), {128});
    FillIfEmpty(n->mutable_embedding_hidden(), {128, 128, 128});
    FillIfEmpty(n->mutable_inverse_hidden(), {128, 128, 128});
    return;  // the schema's singular defaults are the paper profile
  }
  // The reference profile (the authors' code, docs/behaviour.md §7).
  FillIfEmpty(n->mutable_rnd_hidden(), {128, 128, 128, 128});
  FillIfEmpty(n->mutable_embedding_hidden(), {128, 128});
  FillIfEmpty(n->mutable_inverse_hidden(), {128, 128});
  CEMRRL_PRESET(n, intrinsic_style, proto::NetworkConfig::RELU_ORTHOGONAL);
  proto::SacConfig* sac = config->mutable_sac();
  CEMRRL_PRESET(sac, discount_rule, proto::SacConfig::PER_STEP);
  CEMRRL_PRESET(sac, reward_scale, 10.0);
  CEMRRL_PRESET(sac, critic_intrinsic_coef, 0.1);
  CEMRRL_PRESET(sac, initial_alpha, 1.0);
  CEMRRL_PRESET(sac, timeouts_terminal, true);
  CEMRRL_PRESET(sac, sampling, proto::SacConfig::TRANSITION_UNIFORM);
  CEMRRL_PRESET(config->mutable_intrinsic(), novelty_loss, proto::IntrinsicConfig::MSE);
  CEMRRL_PRESET(config->mutable_step_size(), base, 5e-10);
  if (!config->has_scenario()) config->set_scenario("circle_crossing(humans=5,profile=reference)");
}

#undef CEMRRL_PRESET

Status ValidateConfig(const RunConfig& config, std::string_view source) {
  const std::string src(source);
  return internal::Validate(config, [&src](std::string_view) { return src; });
}

Status ValidateLearningConfig(const RunConfig& config, std::string_view source) {
  const std::string src(source);
  return internal::ValidateLearning(config, [&src](std::string_view) { return src; });
}

Result<RunConfig> ParseConfig(std::string_view text, std::string_view source,
                              std::span<const std::string> overrides) {
  RunConfig config;
  FirstErrorCollector errors;
  pb::TextFormat::ParseInfoTree tree;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  const std::string owned(text);
  if (!parser.ParseFromString(owned, &config)) {
    int line = errors.line, col = errors.column;
    internal::RefineErrorLocation(text, errors.message, &line, &col);
    const std::string path = internal::FieldPathAt(text, line, col);
    const pb::EnumDescriptor* e = errors.message.find("Unknown enumeration value") !=
                                          std::string::npos
                                      ? EnumAtPath(path)
                                      : nullptr;
    return InvalidArgument(std::string(source) + ":" + std::to_string(line + 1) + ":" +
                           std::to_string(col + 1) + ": " + errors.message +
                           " (field path " + (path.empty() ? "<top>" : path) + ")" +
                           (e ? "; valid: " + EnumValueNames(e) : ""));
  }
  std::set<std::string, std::less<>> overridden;
  auto note_overridden = [&overridden](std::string_view a) {
    std::string p(Trim(a.substr(0, a.find('='))));
    if (p.rfind("--set", 0) == 0) p = std::string(Trim(std::string_view(p).substr(5)));
    if (p.rfind(kScenarioParamPrefix, 0) == 0) p = "scenario";
    overridden.insert(p);
  };
  for (const std::string& o : overrides) {
    if (IsScenarioParamOverride(o)) continue;
    CEMRRL_RETURN_IF_ERROR(ApplyOverride(&config, o));
    note_overridden(o);
  }
  ApplyProfileDefaults(&config);
  // After the profile's default scenario: scenario.K=V edits the string the run will use.
  for (const std::string& o : overrides) {
    if (!IsScenarioParamOverride(o)) continue;
    CEMRRL_RETURN_IF_ERROR(ApplyOverride(&config, o));
    note_overridden(o);
  }
  const std::string src(source);
  const internal::Locator locate = [&](std::string_view path) -> std::string {
    if (overridden.count(path) > 0) return src + " (--set " + std::string(path) + ")";
    return internal::LocateField(&tree, config, src, path);
  };
  CEMRRL_RETURN_IF_ERROR(internal::Validate(config, locate));
  return config;
}

std::string ResolveNextToConfig(const std::string& file, const std::string& config_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path f(file);
  if (f.is_absolute() || fs::exists(f, ec)) return file;
  // The config's folder, then each folder above it: a repository path such as
  // deploy/policies/x.policy in deploy/configs/y.pbtxt is found from any working folder.
  for (fs::path dir = fs::absolute(fs::path(config_path), ec).parent_path(); !dir.empty();
       dir = dir.parent_path()) {
    if (fs::exists(dir / f, ec)) return (dir / f).lexically_normal().string();
    if (dir == dir.parent_path()) break;
  }
  return file;
}

Result<RunConfig> LoadConfig(const std::string& path, std::span<const std::string> overrides) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return NotFound("config file " + path + ": not found (or not a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("config file " + path + ": cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  CEMRRL_ASSIGN_OR_RETURN(RunConfig config, ParseConfig(text.str(), path, overrides));
  if (const std::string& shipped = config.eval().pretrained_policy(); !shipped.empty()) {
    config.mutable_eval()->set_pretrained_policy(ResolveNextToConfig(shipped, path));
  }
  return config;
}

namespace {

// Sets every unset singular field of `msg` (and of its sub-messages, created) to its
// schema default; repeated fields are left as they are.
void FillDefaults(pb::Message* msg) {
  const pb::Descriptor* d = msg->GetDescriptor();
  const pb::Reflection* r = msg->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      FillDefaults(r->MutableMessage(msg, f));
      continue;
    }
    if (r->HasField(*msg, f)) continue;
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_INT32: r->SetInt32(msg, f, f->default_value_int32()); break;
      case pb::FieldDescriptor::CPPTYPE_INT64: r->SetInt64(msg, f, f->default_value_int64()); break;
      case pb::FieldDescriptor::CPPTYPE_UINT32:
        r->SetUInt32(msg, f, f->default_value_uint32());
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(msg, f, f->default_value_uint64());
        break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        r->SetDouble(msg, f, f->default_value_double());
        break;
      case pb::FieldDescriptor::CPPTYPE_FLOAT: r->SetFloat(msg, f, f->default_value_float()); break;
      case pb::FieldDescriptor::CPPTYPE_BOOL: r->SetBool(msg, f, f->default_value_bool()); break;
      case pb::FieldDescriptor::CPPTYPE_ENUM: r->SetEnum(msg, f, f->default_value_enum()); break;
      case pb::FieldDescriptor::CPPTYPE_STRING:
        r->SetString(msg, f, f->default_value_string());
        break;
      case pb::FieldDescriptor::CPPTYPE_MESSAGE: break;
    }
  }
}

}  // namespace

std::string ConfigToTextWithDefaults(const RunConfig& config) {
  RunConfig full = config;
  FillDefaults(&full);
  return ConfigToText(full);
}

std::string ConfigToText(const RunConfig& config) {
  std::string out;
  pb::TextFormat::PrintToString(config, &out);
  return out;
}

}  // namespace cemrrl::idl
