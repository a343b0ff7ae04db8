#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <algorithm>
#include <vector>

#include "config_internal.h"

namespace cemrrl::idl::internal {

namespace {

// Tokenizer errors are the parser's to report; here we only want the tokens.
class SilentCollector : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
};

std::string Join(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) {
    if (p.empty()) continue;
    if (!out.empty()) out += '.';
    out += p;
  }
  return out;
}

}  // namespace

std::string FieldPathAt(std::string_view text, int line, int col) {
  namespace io = google::protobuf::io;
  io::ArrayInputStream input(text.data(), static_cast<int>(text.size()));
  SilentCollector silent;
  io::Tokenizer tok(&input, &silent);
  tok.set_comment_style(io::Tokenizer::SH_COMMENT_STYLE);
  std::vector<std::string> stack;
  std::string current, prev;
  while (tok.Next()) {
    const io::Tokenizer::Token& t = tok.current();
    if (t.line > line || (t.line == line && t.column > col)) break;
    if (t.text == "{" || t.text == "<") {
      stack.push_back(current);
      current.clear();
    } else if ((t.text == "}" || t.text == ">") && !stack.empty()) {
      stack.pop_back();
      current.clear();
    } else if (t.type == io::Tokenizer::TYPE_IDENTIFIER && prev != ":" && prev != "," &&
               prev != "[" && prev != "-") {
      current = t.text;  // an identifier in name position is a field name
    }
    prev = t.text;
  }
  stack.push_back(current);
  return Join(stack);
}

void RefineErrorLocation(std::string_view text, std::string_view message, int* line, int* col) {
  constexpr std::string_view kEnum = "Unknown enumeration value of \"";
  const size_t at = message.find(kEnum);
  if (at == std::string_view::npos) return;
  const size_t start = at + kEnum.size();
  const size_t end = message.find('"', start);
  if (end == std::string_view::npos || end == start) return;
  const std::string_view value = message.substr(start, end - start);
  // Offset of the reported position, then the last occurrence of the value before it.
  size_t offset = 0;
  for (int l = 0; l < *line && offset < text.size(); ++l) {
    const size_t nl = text.find('\n', offset);
    offset = nl == std::string_view::npos ? text.size() : nl + 1;
  }
  offset = std::min(text.size(), offset + static_cast<size_t>(std::max(*col, 0)));
  const size_t found = text.substr(0, offset).rfind(value);
  if (found == std::string_view::npos) return;
  const size_t line_start = text.rfind('\n', found == 0 ? 0 : found - 1);
  *line = 0;
  for (size_t i = 0; i < found; ++i) *line += text[i] == '\n' ? 1 : 0;
  *col = static_cast<int>(line_start == std::string_view::npos || found == 0
                              ? found
                              : found - line_start - 1);
}

std::string LocateField(const google::protobuf::TextFormat::ParseInfoTree* tree,
                        const proto::RunConfig& config, std::string_view source,
                        std::string_view path) {
  const google::protobuf::Descriptor* desc = config.GetDescriptor();
  std::string_view rest = path;
  while (tree != nullptr && desc != nullptr) {
    const size_t dot = rest.find('.');
    const std::string name(rest.substr(0, dot));
    const google::protobuf::FieldDescriptor* field = desc->FindFieldByName(name);
    if (field == nullptr) break;
    const int index = field->is_repeated() ? 0 : -1;
    if (dot == std::string_view::npos) {
      const google::protobuf::TextFormat::ParseLocation loc = tree->GetLocation(field, index);
      if (loc.line < 0) break;
      return std::string(source) + ":" + std::to_string(loc.line + 1) + ":" +
             std::to_string(loc.column + 1);
    }
    tree = tree->GetTreeForNested(field, index);
    desc = field->message_type();
    rest = rest.substr(dot + 1);
  }
  return std::string(source);
}

}  // namespace cemrrl::idl::internal
