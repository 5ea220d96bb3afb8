#include "aquatof/score/coloured_ply.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"

namespace aquatof {

namespace {

struct Property {
  std::string name;
  std::string type;  // PLY scalar type name
  bool is_list = false;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
};

std::size_t SizeOf(std::string_view type) {
  if (type == "char" || type == "int8" || type == "uchar" || type == "uint8") return 1;
  if (type == "short" || type == "int16" || type == "ushort" || type == "uint16") return 2;
  if (type == "int" || type == "int32" || type == "uint" || type == "uint32") return 4;
  if (type == "float" || type == "float32") return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

bool IsReal(std::string_view type) {
  return type == "float" || type == "float32" || type == "double" || type == "float64";
}

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t pos = 0;
  while (pos < line.size()) {
    while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t' || line[pos] == '\r')) ++pos;
    const std::size_t start = pos;
    while (pos < line.size() && line[pos] != ' ' && line[pos] != '\t' && line[pos] != '\r') ++pos;
    if (pos > start) tokens.push_back(line.substr(start, pos - start));
  }
  return tokens;
}

// A binary scalar of the given type at `data`, as a double (little-endian machine).
double DecodeBinary(const char* data, std::string_view type) {
  const auto read = [&](auto value) {
    std::memcpy(&value, data, sizeof value);
    return static_cast<double>(value);
  };
  if (type == "char" || type == "int8") return read(std::int8_t{});
  if (type == "uchar" || type == "uint8") return read(std::uint8_t{});
  if (type == "short" || type == "int16") return read(std::int16_t{});
  if (type == "ushort" || type == "uint16") return read(std::uint16_t{});
  if (type == "int" || type == "int32") return read(std::int32_t{});
  if (type == "uint" || type == "uint32") return read(std::uint32_t{});
  if (type == "float" || type == "float32") return read(float{});
  return read(double{});
}

unsigned char ToChannel(double value, bool real) {
  if (!std::isfinite(value)) return 0;
  if (real) value *= 255.0;
  return static_cast<unsigned char>(std::lround(std::clamp(value, 0.0, 255.0)));
}

}  // namespace

ColouredMesh ReadColouredPly(const std::filesystem::path& path) {
  const std::string file = path.string();
  ColouredMesh out;
  out.mesh = ReadPly(path);  // validates the header and the geometry
  const std::string bytes = ReadFile(path);

  // The header again, for the layout (ReadPly has accepted it, so it is well formed).
  std::vector<Element> elements;
  bool binary = false;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t end = std::min(bytes.find('\n', pos), bytes.size());
    const std::string_view line(bytes.data() + pos, end - pos);
    pos = std::min(end + 1, bytes.size());
    const std::vector<std::string_view> tokens = Split(line);
    if (tokens.empty()) continue;
    if (tokens[0] == "end_header") break;
    if (tokens[0] == "format" && tokens.size() >= 2) binary = tokens[1] != "ascii";
    if (tokens[0] == "element" && tokens.size() == 3) {
      Element& element = elements.emplace_back();
      element.name = std::string(tokens[1]);
      std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), element.count);
    }
    if (tokens[0] == "property" && !elements.empty() && tokens.size() >= 3) {
      Property property;
      property.is_list = tokens[1] == "list";
      property.type = std::string(property.is_list ? tokens[tokens.size() - 2] : tokens[1]);
      property.name = std::string(tokens.back());
      elements.back().properties.push_back(property);
    }
  }
  const auto vertex_it = std::find_if(elements.begin(), elements.end(),
                                      [](const Element& e) { return e.name == "vertex"; });
  if (vertex_it == elements.end()) return out;
  const Element& vertex = *vertex_it;

  // Indices of the colour properties.
  const std::array<std::array<const char*, 3>, 3> names = {{{"red", "r", "diffuse_red"},
                                                            {"green", "g", "diffuse_green"},
                                                            {"blue", "b", "diffuse_blue"}}};
  std::array<int, 3> channel_property = {-1, -1, -1};
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
      for (const char* name : names[c]) {
        if (vertex.properties[p].name == name) channel_property[c] = static_cast<int>(p);
      }
    }
  }
  const int found = static_cast<int>(std::count_if(channel_property.begin(), channel_property.end(),
                                                   [](int p) { return p >= 0; }));
  if (found == 0) return out;
  if (found != 3) {
    throw InputError(file, 0, "vertex", "has only some of the colour properties red, green, blue");
  }
  for (const Property& property : vertex.properties) {
    if (property.is_list) {
      throw InputError(file, 0, "vertex." + property.name,
                       "list-valued vertex properties are not supported with colours");
    }
  }

  out.colours.resize(vertex.count);
  if (binary) {
    std::size_t offset = pos;
    for (auto it = elements.begin(); it != vertex_it; ++it) {
      for (const Property& property : it->properties) {
        if (property.is_list) {
          throw InputError(file, 0, it->name,
                           "an element with list properties before the vertices is not supported "
                           "for colours");
        }
        offset += it->count * SizeOf(property.type);
      }
    }
    std::vector<std::size_t> property_offset(vertex.properties.size());
    std::size_t stride = 0;
    for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
      property_offset[p] = stride;
      stride += SizeOf(vertex.properties[p].type);
    }
    if (offset + stride * vertex.count > bytes.size()) {
      throw InputError(file, 0, "vertex", "the file ends inside the vertex data");
    }
    for (std::size_t v = 0; v < vertex.count; ++v) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::size_t p = static_cast<std::size_t>(channel_property[c]);
        const std::string& type = vertex.properties[p].type;
        out.colours[v][static_cast<Eigen::Index>(c)] =
            ToChannel(DecodeBinary(bytes.data() + offset + v * stride + property_offset[p], type),
                      IsReal(type));
      }
    }
    return out;
  }

  // ASCII: one line per item of each element, in order.
  std::size_t skip = 0;
  for (auto it = elements.begin(); it != vertex_it; ++it) skip += it->count;
  std::size_t item = 0;
  int line_number = 0;
  for (const char* c = bytes.data(); c < bytes.data() + pos; ++c) line_number += *c == '\n';
  while (pos < bytes.size() && item < skip + vertex.count) {
    const std::size_t end = std::min(bytes.find('\n', pos), bytes.size());
    const std::string_view line(bytes.data() + pos, end - pos);
    pos = std::min(end + 1, bytes.size());
    ++line_number;
    const std::vector<std::string_view> tokens = Split(line);
    if (tokens.empty()) continue;
    if (item++ < skip) continue;
    const std::size_t v = item - 1 - skip;
    for (std::size_t c = 0; c < 3; ++c) {
      const std::size_t p = static_cast<std::size_t>(channel_property[c]);
      double value = 0;
      const std::string_view token = p < tokens.size() ? tokens[p] : std::string_view();
      const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
      if (token.empty() || ec != std::errc() || ptr != token.data() + token.size()) {
        throw InputError(file, line_number, "vertex." + vertex.properties[p].name,
                         "is not a number");
      }
      out.colours[v][static_cast<Eigen::Index>(c)] =
          ToChannel(value, IsReal(vertex.properties[p].type));
    }
  }
  if (item < skip + vertex.count) {
    throw InputError(file, line_number, "vertex", "the file ends inside the vertex data");
  }
  return out;
}

}  // namespace aquatof
