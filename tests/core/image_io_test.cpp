// Tests for core/image_io.h. Oracles: identity of write-then-read (bit-exact, since PNG and
// EXR FLOAT with ZIP are lossless), and the PNG specification itself, through a tiny PNG encoder
// written here (stored deflate blocks, no compression) that produces files independently of
// OpenCV: the 16-bit one pins the byte order, the 8-bit and RGB ones are the wrong-type inputs.
#include "aquatof/core/image_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using testing::ListEntries;
using testing::WriteText;

// A fresh directory per test, removed afterwards.
class ImageIoTestBase : public ::testing::Test {
 protected:
  static std::string RandomBytes(std::size_t n, unsigned seed) {
    std::mt19937 engine(seed);  // fixed seed: the same bytes on every run
    std::uniform_int_distribution<int> byte(0, 255);
    std::string bytes;
    for (std::size_t i = 0; i < n; ++i) bytes.push_back(static_cast<char>(byte(engine)));
    return bytes;
  }

  testing::TempDir temp_dir_;
  const fs::path root_ = temp_dir_.path();
};

class Png16Test : public ImageIoTestBase {};
class ExrTest : public ImageIoTestBase {};

// Expects `f` to throw InputError whose single-line message names `path` and contains `part`.
template <typename F>
void ExpectInputError(F&& f, const fs::path& path, const std::string& part = "") {
  try {
    f();
    ADD_FAILURE() << "expected InputError for " << path;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_NE(message.find(part), std::string::npos) << message;
  }
}

// --- A minimal PNG encoder (PNG spec, RFC 1950/1951 stored blocks) -----------------------------

std::uint32_t Crc32(const std::string& bytes) {
  std::uint32_t crc = 0xffffffffu;
  for (const char c : bytes) {
    crc ^= static_cast<unsigned char>(c);
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? (crc >> 1) ^ 0xedb88320u : crc >> 1;
  }
  return crc ^ 0xffffffffu;
}

void PutBigEndian32(std::string& out, std::uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out.push_back(static_cast<char>((value >> shift) & 0xffu));
  }
}

std::string Chunk(const std::string& type, const std::string& data) {
  std::string chunk;
  PutBigEndian32(chunk, static_cast<std::uint32_t>(data.size()));
  const std::string body = type + data;
  chunk += body;
  PutBigEndian32(chunk, Crc32(body));
  return chunk;
}

std::string ZlibStored(const std::string& raw) {
  std::string out = "\x78\x01";
  std::size_t pos = 0;
  do {
    const std::size_t n = std::min<std::size_t>(raw.size() - pos, 65535);
    const bool last = pos + n == raw.size();
    out.push_back(last ? '\x01' : '\x00');
    const auto len = static_cast<std::uint16_t>(n);
    const auto nlen = static_cast<std::uint16_t>(~len);
    out.push_back(static_cast<char>(len & 0xffu));
    out.push_back(static_cast<char>(len >> 8));
    out.push_back(static_cast<char>(nlen & 0xffu));
    out.push_back(static_cast<char>(nlen >> 8));
    out += raw.substr(pos, n);
    pos += n;
  } while (pos < raw.size());
  std::uint32_t a = 1;
  std::uint32_t b = 0;
  for (const char c : raw) {
    a = (a + static_cast<unsigned char>(c)) % 65521u;
    b = (b + a) % 65521u;
  }
  PutBigEndian32(out, (b << 16) | a);
  return out;
}

// `rows` holds height rows of raw samples (big-endian for 16 bits), without filter bytes.
std::string EncodePng(int width, int height, int bit_depth, int color_type,
                      const std::vector<std::string>& rows) {
  std::string ihdr;
  PutBigEndian32(ihdr, static_cast<std::uint32_t>(width));
  PutBigEndian32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.push_back(static_cast<char>(bit_depth));
  ihdr.push_back(static_cast<char>(color_type));
  ihdr += std::string(3, '\0');  // deflate, adaptive filtering, no interlace
  std::string raw;
  for (const std::string& row : rows) raw += '\0' + row;  // filter type 0 (None)
  return std::string("\x89PNG\r\n\x1a\n", 8) + Chunk("IHDR", ihdr) +
         Chunk("IDAT", ZlibStored(raw)) + Chunk("IEND", "");
}

std::string BigEndian16(std::uint16_t value) {
  return {static_cast<char>(value >> 8), static_cast<char>(value & 0xffu)};
}

// --- PNG ------------------------------------------------------------------------------------

TEST_F(Png16Test, RoundTripIsExactIncludingZeroAndMax) {
  ImageU16 image;
  image.width = 7;
  image.height = 5;
  image.pixels.resize(35);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] = static_cast<std::uint16_t>((i * 2654435761u) & 0xffffu);
  }
  image.at(0, 0) = 0;
  image.at(6, 0) = 65535;
  image.at(0, 4) = 1;
  image.at(6, 4) = 65534;
  image.at(3, 2) = 256;  // distinguishes byte orders
  const fs::path path = root_ / "depth" / "000000.png";
  WritePng16(path, image);
  const ImageU16 read = ReadPng16(path);
  EXPECT_EQ(read.width, 7);
  EXPECT_EQ(read.height, 5);
  EXPECT_EQ(read.pixels, image.pixels);
  EXPECT_EQ(ListEntries(path.parent_path()), std::vector<std::string>{"000000.png"});

  image.at(1, 1) = 42;  // overwriting is allowed (the dataset directory is staged as a whole)
  WritePng16(path, image);
  EXPECT_EQ(ReadPng16(path).pixels, image.pixels);
  EXPECT_EQ(ListEntries(path.parent_path()), std::vector<std::string>{"000000.png"});
}

TEST_F(Png16Test, ReadsAnIndependentlyEncoded16BitPng) {
  // Oracle: the PNG spec stores 16-bit samples big-endian, row by row.
  const fs::path path = root_ / "hand.png";
  WriteText(path, EncodePng(3, 2, 16, 0,
                            {BigEndian16(0) + BigEndian16(1) + BigEndian16(258),
                             BigEndian16(4096) + BigEndian16(65535) + BigEndian16(7)}));
  const ImageU16 image = ReadPng16(path);
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  EXPECT_EQ(image.pixels, (std::vector<std::uint16_t>{0, 1, 258, 4096, 65535, 7}));
}

TEST_F(Png16Test, RejectsAn8BitPng) {
  const fs::path path = root_ / "eight.png";
  WriteText(path, EncodePng(2, 2, 8, 0, {"\x01\x02", "\x03\x04"}));
  ExpectInputError([&] { ReadPng16(path); }, path, "8 bits");
}

TEST_F(Png16Test, RejectsAThreeChannelPng) {
  const fs::path path = root_ / "rgb.png";
  const std::string pixel = BigEndian16(1) + BigEndian16(2) + BigEndian16(3);
  WriteText(path, EncodePng(2, 1, 16, 2, {pixel + pixel}));
  ExpectInputError([&] { ReadPng16(path); }, path, "3 channel");
}

TEST_F(Png16Test, RejectsMissingFileRandomBytesAndCorruptData) {
  const fs::path missing = root_ / "missing.png";
  ExpectInputError([&] { ReadPng16(missing); }, missing);

  const fs::path random = root_ / "random.png";
  WriteText(random, RandomBytes(1000, 1));
  ExpectInputError([&] { ReadPng16(random); }, random);

  // A valid signature followed by garbage, and a valid file cut short.
  const fs::path corrupt = root_ / "corrupt.png";
  WriteText(corrupt, std::string("\x89PNG\r\n\x1a\n", 8) + RandomBytes(1000, 2));
  ExpectInputError([&] { ReadPng16(corrupt); }, corrupt);

  const std::string good =
      EncodePng(64, 64, 16, 0, std::vector<std::string>(64, RandomBytes(128, 3)));
  const fs::path truncated = root_ / "truncated.png";
  WriteText(truncated, good.substr(0, good.size() / 2));
  ExpectInputError([&] { ReadPng16(truncated); }, truncated, "truncated");

  // One flipped bit inside the pixel data: the chunk CRC catches it.
  std::string flipped = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  const fs::path damaged = root_ / "damaged.png";
  WriteText(damaged, flipped);
  ExpectInputError([&] { ReadPng16(damaged); }, damaged, "CRC mismatch in chunk IDAT");

  // Sound chunks around pixel data that is not a zlib stream: only the decoder can tell.
  // (libpng prints its own complaint to stderr here; OpenCV gives no way to silence it.)
  std::string ihdr;
  PutBigEndian32(ihdr, 2);
  PutBigEndian32(ihdr, 2);
  ihdr += std::string("\x10\x00\x00\x00\x00", 5);
  const fs::path undecodable = root_ / "undecodable.png";
  WriteText(undecodable, std::string("\x89PNG\r\n\x1a\n", 8) + Chunk("IHDR", ihdr) +
                             Chunk("IDAT", RandomBytes(64, 6)) + Chunk("IEND", ""));
  ExpectInputError([&] { ReadPng16(undecodable); }, undecodable, "cannot decode");
}

TEST_F(Png16Test, WriteRejectsAnInconsistentImage) {
  ImageU16 image;
  image.width = 4;
  image.height = 4;
  image.pixels.resize(15);
  EXPECT_THROW(WritePng16(root_ / "bad.png", image), RuntimeError);
  EXPECT_TRUE(ListEntries(root_).empty());
}

// --- EXR ------------------------------------------------------------------------------------

std::uint32_t Bits(float value) {
  return std::bit_cast<std::uint32_t>(value);
}

ExrImage MakeFrame() {
  // The dataset layout's channels, deliberately not in alphabetical order.
  const std::vector<std::string> names = {"depth",  "amplitude", "true_x",
                                          "true_y", "true_z",    "invalid_reason"};
  const std::vector<float> specials = {0.0f,
                                       -0.0f,
                                       1e-30f,
                                       -1e-30f,
                                       1.0f / 3.0f,
                                       std::numeric_limits<float>::min(),
                                       std::numeric_limits<float>::denorm_min(),
                                       std::numeric_limits<float>::max(),
                                       std::numeric_limits<float>::lowest(),
                                       std::numeric_limits<float>::infinity(),
                                       65504.0f,  // HALF's max: a lossy writer would show here
                                       0.1f};
  ExrImage image;
  image.width = 4;
  image.height = 3;
  for (std::size_t c = 0; c < names.size(); ++c) {
    ExrChannel channel{names[c], {}};
    for (std::size_t i = 0; i < 12; ++i) {
      channel.pixels.push_back(specials[(i + c) % specials.size()] * static_cast<float>(c + 1));
    }
    image.channels.push_back(channel);
  }
  return image;
}

TEST_F(ExrTest, RoundTripIsBitExactAndKeepsChannelOrder) {
  const ExrImage image = MakeFrame();
  const fs::path path = root_ / "exr" / "000000.exr";
  WriteExr(path, image);
  EXPECT_EQ(ListEntries(path.parent_path()), std::vector<std::string>{"000000.exr"});

  const ExrImage read = ReadExr(path);
  EXPECT_EQ(read.width, 4);
  EXPECT_EQ(read.height, 3);
  ASSERT_EQ(read.channels.size(), image.channels.size());
  for (std::size_t c = 0; c < image.channels.size(); ++c) {
    EXPECT_EQ(read.channels[c].name, image.channels[c].name);
    ASSERT_EQ(read.channels[c].pixels.size(), image.channels[c].pixels.size());
    for (std::size_t i = 0; i < image.channels[c].pixels.size(); ++i) {
      EXPECT_EQ(Bits(read.channels[c].pixels[i]), Bits(image.channels[c].pixels[i]))
          << image.channels[c].name << " pixel " << i;
    }
  }
  ASSERT_NE(read.Find("true_y"), nullptr);
  EXPECT_EQ(read.Find("true_y"), &read.channels[3]);
  EXPECT_EQ(read.Find("no_such_channel"), nullptr);
}

TEST_F(ExrTest, CorruptTruncatedOrMissingFilesThrowInputError) {
  const fs::path missing = root_ / "missing.exr";
  ExpectInputError([&] { ReadExr(missing); }, missing);

  const fs::path random = root_ / "random.exr";
  WriteText(random, RandomBytes(4096, 4));
  ExpectInputError([&] { ReadExr(random); }, random);

  // EXR magic and version, then garbage.
  const fs::path corrupt = root_ / "corrupt.exr";
  WriteText(corrupt, std::string("\x76\x2f\x31\x01\x02\x00\x00\x00", 8) + RandomBytes(4096, 5));
  ExpectInputError([&] { ReadExr(corrupt); }, corrupt);

  const fs::path good = root_ / "good.exr";
  ExrImage image = MakeFrame();
  image.width = 64;
  image.height = 64;
  for (ExrChannel& channel : image.channels) {
    channel.pixels.resize(64 * 64);
    for (std::size_t i = 0; i < channel.pixels.size(); ++i) {
      channel.pixels[i] = static_cast<float>(i % 977) * 0.37f;
    }
  }
  WriteExr(good, image);
  const std::string bytes = ReadFile(good);
  const fs::path truncated = root_ / "truncated.exr";
  WriteText(truncated, bytes.substr(0, bytes.size() / 2));
  ExpectInputError([&] { ReadExr(truncated); }, truncated);
}

TEST_F(ExrTest, WriteRejectsInconsistentChannels) {
  ExrImage image = MakeFrame();
  image.channels[2].pixels.pop_back();
  EXPECT_THROW(WriteExr(root_ / "short.exr", image), RuntimeError);
  image = MakeFrame();
  image.channels[2].name = "depth";
  EXPECT_THROW(WriteExr(root_ / "repeated.exr", image), RuntimeError);
  EXPECT_TRUE(ListEntries(root_).empty());
}

}  // namespace
}  // namespace aquatof
