#pragma once
// Typed reading of JSON input (dataset.json, sequence.json, calib.json, cell.json, ...): every
// value is reached through a JsonNode that knows its file and its key path, so a missing key or
// a value of the wrong type is an InputError "FILE: frames.3.rotation_xyzw: expected [x, y, z,
// w]" (exit 2), never the JSON library's own exception.
#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace aquatof {

class JsonNode {
 public:
  // The document of a file; InputError naming the file if it cannot be read or is not JSON.
  static JsonNode Load(const std::filesystem::path& file);
  // The document of `text`; `name` stands for the file in messages.
  static JsonNode Parse(const std::string& text, const std::string& name);
  // A node over an existing value (kept alive by the node).
  static JsonNode Wrap(nlohmann::json value, const std::string& name);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // "" for the root, else "a.b.3.c"
  const nlohmann::json& value() const { return *node_; }

  bool IsObject() const { return node_->is_object(); }
  bool IsArray() const { return node_->is_array(); }
  bool IsNull() const { return node_->is_null(); }
  bool IsNumber() const { return node_->is_number(); }
  bool IsString() const { return node_->is_string(); }

  // Object members. Has: this is an object with the key. At: the key must exist (this must be an
  // object). Optional: nullopt when the key is absent or null.
  bool Has(const std::string& key) const;
  JsonNode At(const std::string& key) const;
  std::optional<JsonNode> Optional(const std::string& key) const;
  // Every member of an object, in the document's order; InputError at the first key not in
  // `known` (a strict record: a misspelt optional key is not silently ignored).
  void RequireKnownKeys(const std::vector<std::string>& known) const;
  std::vector<std::pair<std::string, JsonNode>> Members() const;
  // Array elements (this must be an array).
  std::vector<JsonNode> Elements() const;
  std::size_t size() const;

  // This value as a type; InputError "expected ..." otherwise.
  double Number() const;  // a finite number
  double NumberIn(double min, double max) const;
  long long Integer() const;  // a number with an integral value
  long long IntegerIn(long long min, long long max) const;
  bool Bool() const;
  std::string String() const;
  std::vector<double> Numbers(std::size_t expected_length) const;
  Eigen::Vector2d Vector2() const;
  Eigen::Vector3d Vector3() const;
  std::vector<std::string> Strings() const;

  // Required members of this object, typed.
  double Number(const std::string& key) const { return At(key).Number(); }
  long long Integer(const std::string& key) const { return At(key).Integer(); }
  bool Bool(const std::string& key) const { return At(key).Bool(); }
  std::string String(const std::string& key) const { return At(key).String(); }
  // Optional members: the fallback when the key is absent (a present value must have the type).
  double Number(const std::string& key, double fallback) const;
  long long Integer(const std::string& key, long long fallback) const;
  bool Bool(const std::string& key, bool fallback) const;
  std::string String(const std::string& key, const std::string& fallback) const;

  // InputError "FILE: PATH: message", and the same for the member `key` (present or not).
  [[noreturn]] void Fail(const std::string& message) const;
  [[noreturn]] void FailAt(const std::string& key, const std::string& message) const;

 private:
  JsonNode(std::shared_ptr<const nlohmann::json> root, const nlohmann::json* node, std::string file,
           std::string path);
  JsonNode Child(const nlohmann::json* node, const std::string& segment) const;
  [[noreturn]] void Expected(const std::string& what) const;

  std::shared_ptr<const nlohmann::json> root_;
  const nlohmann::json* node_;
  std::string file_;
  std::string path_;
};

}  // namespace aquatof
