#include "cemrrl/policy/team_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <Eigen/Core>

namespace cemrrl::policy {

struct TeamPolicy::Scratch {
  Eigen::MatrixXf a, b;  // ping-pong activations, [width, 1]
};

namespace {

constexpr char kMagic[] = "CEMRRL-TEAM-POLICY\n";
constexpr char kHeaderEnd[] = "end\n";

// FNV-1a, 64 bit: a checksum over everything before it, so a damaged or truncated file
// is refused instead of driving a robot with garbage.
uint64_t Fnv1a(const char* data, size_t n, uint64_t h = 1469598103934665603ULL) {
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

std::string LayerShapes(const std::vector<Layer>& layers) {
  std::string s;
  for (const Layer& l : layers) {
    if (!s.empty()) s += ",";
    s += std::to_string(l.in) + "x" + std::to_string(l.out);
  }
  return s;
}

// "79x256,256x256,256x4" -> {{79,256},{256,256},{256,4}}; empty on a malformed string.
std::vector<std::pair<int, int>> ParseShapes(const std::string& s) {
  std::vector<std::pair<int, int>> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    int in = 0, o = 0;
    char x = 0;
    std::stringstream is(item);
    if (!(is >> in >> x >> o) || x != 'x' || in <= 0 || o <= 0 || in > 1 << 16 || o > 1 << 16) {
      return {};
    }
    out.emplace_back(in, o);
  }
  return out;
}

bool Fail(std::string* error, const std::string& path, const std::string& what) {
  if (error != nullptr) *error = "policy file '" + path + "': " + what;
  return false;
}

}  // namespace

TeamPolicy::TeamPolicy(std::array<std::vector<Layer>, kRobots> robots,
                       std::map<std::string, std::string> header)
    : robots_(std::move(robots)),
      header_(std::move(header)),
      scratch_(std::make_shared<Scratch>()) {
  const auto number = [&](const char* key, double absent) {
    const auto it = header_.find(key);
    return it == header_.end() ? absent : std::strtod(it->second.c_str(), nullptr);
  };
  residual_scale_ = number("residual_scale", 0.0);
  residual_filter_ = number("residual_filter", 1.0);
  header_["format_version"] =
      std::to_string(residual_scale_ > 0.0 ? kResidualFormatVersion : kFormatVersion);
  header_["observation_spec_version"] = std::to_string(kObservationSpecVersion);
  header_["obs_dim"] = std::to_string(robots_[0].front().in);
  header_["action_dim"] = std::to_string(kActionDim);
  header_["activation"] = "relu";
  header_["output"] = "tanh of the first action_dim outputs (the Gaussian mean)";
  header_["layers"] = LayerShapes(robots_[0]);
}

bool TeamPolicy::Write(const std::string& path, std::string* error) const {
  std::string body = kMagic;
  for (const auto& [k, v] : header_) {
    if (k.find('=') != std::string::npos || k.find('\n') != std::string::npos ||
        v.find('\n') != std::string::npos) {
      return Fail(error, path, "header field '" + k + "' has '=' or a newline");
    }
    body += k + "=" + v + "\n";
  }
  body += kHeaderEnd;
  for (const std::vector<Layer>& layers : robots_) {
    if (LayerShapes(layers) != header_.at("layers")) {
      return Fail(error, path, "the robots' networks differ in shape");
    }
    for (const Layer& l : layers) {
      if (l.weight.size() != static_cast<size_t>(l.in) * l.out ||
          l.bias.size() != static_cast<size_t>(l.out)) {
        return Fail(error, path, "a layer's sizes do not match its shape");
      }
      body.append(reinterpret_cast<const char*>(l.weight.data()), l.weight.size() * sizeof(float));
      body.append(reinterpret_cast<const char*>(l.bias.data()), l.bias.size() * sizeof(float));
    }
  }
  const uint64_t sum = Fnv1a(body.data(), body.size());
  body.append(reinterpret_cast<const char*>(&sum), sizeof(sum));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Fail(error, path, "cannot open '" + tmp + "' for writing");
    f.write(body.data(), static_cast<std::streamsize>(body.size()));
    f.flush();
    if (!f) return Fail(error, path, "writing failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Fail(error, path, "rename from '" + tmp + "' failed: " + ec.message());
  return true;
}

std::optional<TeamPolicy> TeamPolicy::Load(const std::string& path, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    Fail(error, path, "cannot be opened (missing or unreadable)");
    return std::nullopt;
  }
  const std::string data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t magic = std::strlen(kMagic);
  if (data.compare(0, magic, kMagic) != 0) {
    Fail(error, path, "not a CEMRRL team policy (bad magic)");
    return std::nullopt;
  }
  const size_t end = data.find(std::string("\n") + kHeaderEnd, magic - 1);
  if (end == std::string::npos) {
    Fail(error, path, "truncated: the header never ends");
    return std::nullopt;
  }
  std::map<std::string, std::string> header;
  std::stringstream hs(data.substr(magic, end + 1 - magic));
  std::string line;
  while (std::getline(hs, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) {
      Fail(error, path, "malformed header line '" + line + "'");
      return std::nullopt;
    }
    header[line.substr(0, eq)] = line.substr(eq + 1);
  }
  auto field = [&](const std::string& k) -> std::string {
    const auto it = header.find(k);
    return it == header.end() ? std::string() : it->second;
  };
  const bool residual = field("format_version") == std::to_string(kResidualFormatVersion);
  if (field("format_version") != std::to_string(kFormatVersion) && !residual) {
    Fail(error, path, "format_version '" + field("format_version") + "', this library reads " +
                          std::to_string(kFormatVersion) + " and " +
                          std::to_string(kResidualFormatVersion));
    return std::nullopt;
  }
  // A number in (lo, hi]; an absent field reads as `absent`.
  const auto in_range = [&](const std::string& key, double absent, double lo, double hi) {
    const std::string text = field(key);
    if (text.empty()) return absent > lo && absent <= hi;
    char* end_of_number = nullptr;
    const double v = std::strtod(text.c_str(), &end_of_number);
    return *end_of_number == '\0' && std::isfinite(v) && v > lo && v <= hi;
  };
  if (residual || !field("residual_scale").empty()) {
    // Version and field must agree: a residual file that an old reader would take for a
    // plain policy, or a plain one claiming a scale, is damaged.
    if (!residual || !in_range("residual_scale", 0.0, 0.0, 2.0)) {
      Fail(error, path, "residual_scale '" + field("residual_scale") + "' with format_version " +
                            field("format_version") + " (a residual file is version " +
                            std::to_string(kResidualFormatVersion) + " with a scale in (0, 2])");
      return std::nullopt;
    }
    if (!in_range("residual_filter", 1.0, 0.0, 1.0)) {
      Fail(error, path, "residual_filter '" + field("residual_filter") + "' is not in (0, 1]");
      return std::nullopt;
    }
  }
  if (field("observation_spec_version") != std::to_string(kObservationSpecVersion)) {
    Fail(error, path, "observation_spec_version '" + field("observation_spec_version") +
                          "', this library builds observations of version " +
                          std::to_string(kObservationSpecVersion));
    return std::nullopt;
  }
  const std::vector<std::pair<int, int>> shapes = ParseShapes(field("layers"));
  if (shapes.empty() || shapes.back().second != 2 * kActionDim) {
    Fail(error, path, "malformed layers '" + field("layers") + "'");
    return std::nullopt;
  }
  for (size_t k = 1; k < shapes.size(); ++k) {
    if (shapes[k].first != shapes[k - 1].second) {
      Fail(error, path, "layers '" + field("layers") + "' do not chain");
      return std::nullopt;
    }
  }
  size_t floats = 0;
  for (const auto& [in, out] : shapes) floats += static_cast<size_t>(in) * out + out;
  const size_t weights_at = end + 1 + std::strlen(kHeaderEnd);
  const size_t want = weights_at + kRobots * floats * sizeof(float) + sizeof(uint64_t);
  if (data.size() != want) {
    Fail(error, path, (data.size() < want ? "truncated: " : "trailing bytes: ") +
                          std::to_string(data.size()) + " bytes, the header implies " +
                          std::to_string(want));
    return std::nullopt;
  }
  uint64_t stored = 0;
  std::memcpy(&stored, data.data() + want - sizeof(stored), sizeof(stored));
  if (stored != Fnv1a(data.data(), want - sizeof(stored))) {
    Fail(error, path, "checksum mismatch (the file is damaged)");
    return std::nullopt;
  }
  std::array<std::vector<Layer>, kRobots> robots;
  const char* p = data.data() + weights_at;
  for (auto& layers : robots) {
    for (const auto& [in, out] : shapes) {
      Layer l;
      l.in = in;
      l.out = out;
      l.weight.resize(static_cast<size_t>(in) * out);
      l.bias.resize(out);
      std::memcpy(l.weight.data(), p, l.weight.size() * sizeof(float));
      p += l.weight.size() * sizeof(float);
      std::memcpy(l.bias.data(), p, l.bias.size() * sizeof(float));
      p += l.bias.size() * sizeof(float);
      const auto finite = [](const std::vector<float>& v) {
        return Eigen::Map<const Eigen::VectorXf>(v.data(), v.size()).allFinite();
      };
      if (!finite(l.weight) || !finite(l.bias)) {
        Fail(error, path, "non-finite weights");
        return std::nullopt;
      }
      layers.push_back(std::move(l));
    }
  }
  return TeamPolicy(std::move(robots), std::move(header));
}

std::array<float, kActionDim> TeamPolicy::Act(int robot, std::span<const float> observation) {
  const std::vector<Layer>& layers = robots_.at(robot);
  if (static_cast<int>(observation.size()) != obs_dim()) {
    std::fprintf(stderr, "TeamPolicy::Act: observation has %zu values, the policy reads %d\n",
                 observation.size(), obs_dim());
    std::abort();
  }
  // The same Eigen expressions, shapes and order as the training code's batch-1 forward
  // (Linear: y = W x, y += b; ReLU: max(y, 0); head: tanh(mu + sigma * 0)), so an exported
  // policy acts bit for bit as its checkpoint does.
  const Eigen::Map<const Eigen::MatrixXf> x(observation.data(), obs_dim(), 1);
  const Eigen::MatrixXf* in = nullptr;
  for (size_t k = 0; k < layers.size(); ++k) {
    Eigen::MatrixXf& y = (k % 2 == 0) ? scratch_->a : scratch_->b;
    const Eigen::Map<const Eigen::MatrixXf> w(layers[k].weight.data(), layers[k].out,
                                              layers[k].in);
    const Eigen::Map<const Eigen::MatrixXf> b(layers[k].bias.data(), layers[k].out, 1);
    y.resize(w.rows(), 1);
    if (in == nullptr) {
      y.noalias() = w * Eigen::Ref<const Eigen::MatrixXf>(x);
    } else {
      y.noalias() = w * Eigen::Ref<const Eigen::MatrixXf>(*in);
    }
    y.colwise() += b.col(0);
    if (k + 1 < layers.size()) y = y.cwiseMax(0.0f);
    in = &y;
  }
  const Eigen::MatrixXf mu = in->topRows(kActionDim);
  const Eigen::MatrixXf log_std = in->bottomRows(kActionDim).cwiseMax(-20.0f).cwiseMin(2.0f);
  const Eigen::MatrixXf std = log_std.array().exp().matrix();
  const Eigen::MatrixXf eps = Eigen::MatrixXf::Zero(kActionDim, 1);
  const Eigen::MatrixXf u = (mu.array() + std.array() * eps.array()).matrix();
  const Eigen::MatrixXf a = u.array().tanh().matrix();
  return {a(0, 0), a(1, 0)};
}

std::array<float, kActionDim> TeamPolicy::ActOnController(int robot,
                                                         std::span<const float> observation,
                                                         std::array<float, kActionDim> controller) {
  const std::array<float, kActionDim> r = Act(robot, observation);
  if (residual_scale_ <= 0.0) return r;
  std::array<float, kActionDim> a{};
  for (int k = 0; k < kActionDim; ++k) {
    a[k] = static_cast<float>(
        std::clamp(controller[k] + residual_scale_ * static_cast<double>(r[k]), -1.0, 1.0));
  }
  return a;
}

}  // namespace cemrrl::policy
