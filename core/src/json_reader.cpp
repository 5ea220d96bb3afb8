#include "aquatof/core/json_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"

namespace aquatof {

using nlohmann::json;

JsonNode::JsonNode(std::shared_ptr<const json> root, const json* node, std::string file,
                   std::string path)
    : root_(std::move(root)), node_(node), file_(std::move(file)), path_(std::move(path)) {}

JsonNode JsonNode::Load(const std::filesystem::path& file) {
  return Parse(ReadFile(file), file.string());
}

JsonNode JsonNode::Parse(const std::string& text, const std::string& name) {
  json value;
  try {
    value = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range (1e999).
    throw InputError(name, 0, "", std::string("malformed JSON: ") + e.what());
  }
  return Wrap(std::move(value), name);
}

JsonNode JsonNode::Wrap(json value, const std::string& name) {
  auto root = std::make_shared<const json>(std::move(value));
  const json* node = root.get();
  return JsonNode(std::move(root), node, name, "");
}

JsonNode JsonNode::Child(const json* node, const std::string& segment) const {
  return JsonNode(root_, node, file_, path_.empty() ? segment : path_ + "." + segment);
}

void JsonNode::Fail(const std::string& message) const {
  throw InputError(file_, 0, path_, message);
}

void JsonNode::FailAt(const std::string& key, const std::string& message) const {
  throw InputError(file_, 0, path_.empty() ? key : path_ + "." + key, message);
}

void JsonNode::Expected(const std::string& what) const {
  Fail("expected " + what + ", got " + std::string(node_->type_name()));
}

bool JsonNode::Has(const std::string& key) const {
  return node_->is_object() && node_->contains(key);
}

JsonNode JsonNode::At(const std::string& key) const {
  if (!node_->is_object()) Expected("an object");
  const auto it = node_->find(key);
  if (it == node_->end()) FailAt(key, "missing");
  return Child(&*it, key);
}

std::optional<JsonNode> JsonNode::Optional(const std::string& key) const {
  if (!node_->is_object()) Expected("an object");
  const auto it = node_->find(key);
  if (it == node_->end() || it->is_null()) return std::nullopt;
  return Child(&*it, key);
}

void JsonNode::RequireKnownKeys(const std::vector<std::string>& known) const {
  if (!node_->is_object()) Expected("an object");
  for (auto it = node_->begin(); it != node_->end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      Child(&*it, it.key()).Fail("unknown key");
}

std::vector<std::pair<std::string, JsonNode>> JsonNode::Members() const {
  if (!node_->is_object()) Expected("an object");
  std::vector<std::pair<std::string, JsonNode>> out;
  for (auto it = node_->begin(); it != node_->end(); ++it)
    out.emplace_back(it.key(), Child(&*it, it.key()));
  return out;
}

std::vector<JsonNode> JsonNode::Elements() const {
  if (!node_->is_array()) Expected("a list");
  std::vector<JsonNode> out;
  out.reserve(node_->size());
  for (std::size_t i = 0; i < node_->size(); ++i)
    out.push_back(Child(&(*node_)[i], std::to_string(i)));
  return out;
}

std::size_t JsonNode::size() const {
  if (!node_->is_array() && !node_->is_object()) Expected("a list or an object");
  return node_->size();
}

double JsonNode::Number() const {
  if (!node_->is_number()) Expected("a number");
  const double v = node_->get<double>();
  if (!std::isfinite(v)) Fail("must be finite");
  return v;
}

double JsonNode::NumberIn(double min, double max) const {
  const double v = Number();
  if (!(v >= min && v <= max)) {
    std::ostringstream msg;
    msg << "is " << v << ", allowed [" << min << ", " << max << "]";
    Fail(msg.str());
  }
  return v;
}

long long JsonNode::Integer() const {
  if (node_->is_number_integer()) return node_->get<long long>();
  if (!node_->is_number()) Expected("an integer");
  const double v = node_->get<double>();
  if (!(std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9.0e15)) Expected("an integer");
  return static_cast<long long>(v);
}

long long JsonNode::IntegerIn(long long min, long long max) const {
  const long long v = Integer();
  if (v < min || v > max)
    Fail("is " + std::to_string(v) + ", allowed [" + std::to_string(min) + ", " +
         std::to_string(max) + "]");
  return v;
}

bool JsonNode::Bool() const {
  if (!node_->is_boolean()) Expected("true or false");
  return node_->get<bool>();
}

std::string JsonNode::String() const {
  if (!node_->is_string()) Expected("a string");
  return node_->get<std::string>();
}

std::vector<double> JsonNode::Numbers(std::size_t n) const {
  std::ostringstream what;
  what << "a list of " << n << " numbers";
  if (!node_->is_array()) Expected(what.str());
  if (node_->size() != n) Fail("expected " + what.str() + ", got " + std::to_string(node_->size()));
  std::vector<double> out;
  for (const JsonNode& e : Elements()) out.push_back(e.Number());
  return out;
}

Eigen::Vector2d JsonNode::Vector2() const {
  const std::vector<double> v = Numbers(2);
  return {v[0], v[1]};
}

Eigen::Vector3d JsonNode::Vector3() const {
  const std::vector<double> v = Numbers(3);
  return {v[0], v[1], v[2]};
}

std::vector<std::string> JsonNode::Strings() const {
  std::vector<std::string> out;
  for (const JsonNode& e : Elements()) out.push_back(e.String());
  return out;
}

double JsonNode::Number(const std::string& key, double fallback) const {
  const std::optional<JsonNode> v = Optional(key);
  return v ? v->Number() : fallback;
}

long long JsonNode::Integer(const std::string& key, long long fallback) const {
  const std::optional<JsonNode> v = Optional(key);
  return v ? v->Integer() : fallback;
}

bool JsonNode::Bool(const std::string& key, bool fallback) const {
  const std::optional<JsonNode> v = Optional(key);
  return v ? v->Bool() : fallback;
}

std::string JsonNode::String(const std::string& key, const std::string& fallback) const {
  const std::optional<JsonNode> v = Optional(key);
  return v ? v->String() : fallback;
}

}  // namespace aquatof
