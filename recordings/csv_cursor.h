#pragma once
// The CSV machinery of the recordings' readers (internal to recordings/: no other room includes
// it): a whole file mapped read-only, a cursor that splits lines and fields without copying and
// finds columns by their header name, and cell parsers whose every failure is a
// RecordingFormatError naming the file, line and column. The drone datasets' CSVs have no quoting.

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "recordings/recording.h"

namespace merge::csv {

inline std::string Quote(std::string_view cell) {
  constexpr std::size_t kMax = 40;
  if (cell.size() > kMax) return fmt::format("'{}...'", cell.substr(0, kMax));
  return fmt::format("'{}'", cell);
}

// A whole file mapped read-only into memory: the parser reads the page cache directly (no
// zero-filled buffer, no copy), which halves the time of a 200 MB tracks.csv.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat info {};
    if (fd_ < 0 || ::fstat(fd_, &info) != 0 || !S_ISREG(info.st_mode)) {
      Close();
      throw RecordingFormatError(path.string(), 0, "",
                                 "cannot open the file (missing or unreadable)");
    }
    size_ = static_cast<std::size_t>(info.st_size);
    if (size_ > 0) {
      void* data = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd_, 0);
      if (data == MAP_FAILED) {
        Close();
        throw RecordingFormatError(path.string(), 0, "", "cannot map the file into memory");
      }
      data_ = static_cast<const char*>(data);
      ::madvise(data, size_, MADV_SEQUENTIAL);
    }
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile() { Close(); }

  std::string_view text() const { return std::string_view(data_ == nullptr ? "" : data_, size_); }

 private:
  void Close() {
    if (data_ != nullptr) ::munmap(const_cast<char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
    data_ = nullptr;
    fd_ = -1;
  }
  int fd_ = -1;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

// Splits a CSV buffer (no quoting: the dataset has none) into lines and fields without copying.
class CsvCursor {
 public:
  CsvCursor(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 BOM
    if (!NextLine()) Fail(0, "", "the file is empty (expected a header line)");
    Split(line_text_, &header_);
    for (auto& name : header_) name = Trim(name);
    for (std::size_t i = 0; i < header_.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (header_[i] == header_[j]) {
          Fail(line_, std::string(header_[i]), "appears twice in the header");
        }
      }
    }
  }

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  std::string_view remaining() const { return text_.substr(pos_); }
  const std::vector<std::string_view>& header() const { return header_; }

  /// Index of column `name` in the header, or -1.
  int Find(std::string_view name) const {
    for (std::size_t i = 0; i < header_.size(); ++i) {
      if (header_[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  int Require(std::string_view name) const {
    const int index = Find(name);
    if (index < 0) Fail(1, std::string(name), "missing column (required by the exiD format)");
    return index;
  }

  /// Advances to the next non-blank data line; false at the end of the file.
  bool NextRow() {
    while (NextLine()) {
      if (Trim(line_text_).empty()) continue;
      Split(line_text_, &fields_);
      if (fields_.size() != header_.size()) {
        Fail(line_, "",
             fmt::format("expected {} comma-separated fields as in the header, got {}",
                         header_.size(), fields_.size()));
      }
      return true;
    }
    return false;
  }
  const std::vector<std::string_view>& fields() const { return fields_; }

  [[noreturn]] void Fail(std::size_t line, const std::string& column,
                         const std::string& message) const {
    throw RecordingFormatError(file_, line, column, message);
  }
  [[noreturn]] void FailCell(std::size_t column, const std::string& message) const {
    Fail(line_, std::string(header_[column]), message);
  }

 private:
  bool NextLine() {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* newline = std::memchr(begin, '\n', text_.size() - pos_);
    std::size_t length = newline != nullptr
                             ? static_cast<std::size_t>(static_cast<const char*>(newline) - begin)
                             : text_.size() - pos_;
    pos_ += length + 1;
    if (length > 0 && begin[length - 1] == '\r') --length;
    line_text_ = std::string_view(begin, length);
    ++line_;
    return true;
  }
  static void Split(std::string_view line, std::vector<std::string_view>* out) {
    out->clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      if (comma == std::string_view::npos) {
        out->push_back(line.substr(start));
        return;
      }
      out->push_back(line.substr(start, comma - start));
      start = comma + 1;
    }
  }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
  std::string_view line_text_;
  std::vector<std::string_view> header_;
  std::vector<std::string_view> fields_;
};

// ---- Cell parsing (all failures name file, line and column through the cursor) -----------------

inline bool TryParseDouble(std::string_view cell, double* value) {
  const char* end = cell.data() + cell.size();
  auto [ptr, ec] = std::from_chars(cell.data(), end, *value);
  if (ec == std::errc() && ptr == end && !cell.empty()) return true;
  const std::string_view trimmed = Trim(cell);
  if (trimmed.size() == cell.size() || trimmed.empty()) return false;
  return TryParseDouble(trimmed, value);
}

template <typename T>
bool TryParseInteger(std::string_view cell, T* value) {
  const char* end = cell.data() + cell.size();
  auto [ptr, ec] = std::from_chars(cell.data(), end, *value);
  if (ec == std::errc() && !cell.empty()) {
    if (ptr == end) return true;
    // pandas writes integer columns holding NaN as floats ("12.0"): accept an all-zero fraction.
    if (*ptr == '.') {
      const char* p = ptr + 1;
      while (p != end && *p == '0') ++p;
      if (p == end) return true;
    }
  }
  const std::string_view trimmed = Trim(cell);
  if (trimmed.size() == cell.size() || trimmed.empty()) return false;
  return TryParseInteger(trimmed, value);
}

// A finite number: from_chars also reads "nan" / "inf", which no exiD value column may hold
// (positions, sizes, velocities, headings, meta values); `allow_non_finite` admits them where
// pandas may write them (the lead* columns: inf when the relative speed is zero).
inline double ParseDoubleCell(const CsvCursor& csv, std::size_t column, std::string_view cell,
                       bool allow_non_finite = false) {
  double value = 0.0;
  if (!TryParseDouble(cell, &value)) {
    csv.FailCell(column, fmt::format("expected a number, got {}", Quote(cell)));
  }
  if (!allow_non_finite && !std::isfinite(value)) {
    csv.FailCell(column, fmt::format("expected a finite number, got {}", Quote(cell)));
  }
  return value;
}

// A size (width, length): finite and > 0.
inline double ParseSizeCell(const CsvCursor& csv, std::size_t column, std::string_view cell) {
  const double value = ParseDoubleCell(csv, column, cell);
  if (!(value > 0.0)) {
    csv.FailCell(column, fmt::format("expected a size > 0 [m], got {}", Quote(cell)));
  }
  return value;
}

template <typename T = int>
T ParseIntCell(const CsvCursor& csv, std::size_t column, std::string_view cell) {
  T value = 0;
  if (!TryParseInteger(cell, &value)) {
    csv.FailCell(column, fmt::format("expected an integer, got {}", Quote(cell)));
  }
  return value;
}

template <typename T>
void ParseListCell(const CsvCursor& csv, std::size_t column, std::string_view cell,
                   ListColumn<T>* out) {
  if (!Trim(cell).empty()) {
    std::size_t start = 0;
    while (true) {
      const std::size_t semicolon = cell.find(';', start);
      const std::string_view item = cell.substr(
          start, semicolon == std::string_view::npos ? std::string_view::npos : semicolon - start);
      T value{};
      bool ok = false;
      if constexpr (std::is_floating_point_v<T>) {
        ok = TryParseDouble(item, &value) && std::isfinite(value);
      } else {
        ok = TryParseInteger(item, &value);
      }
      if (!ok) {
        csv.FailCell(column,
                     fmt::format("expected a ';'-separated list of {}, got {} (item {})",
                                 std::is_floating_point_v<T> ? "finite numbers" : "integers",
                                 Quote(cell), Quote(item)));
      }
      out->values.push_back(value);
      if (semicolon == std::string_view::npos) break;
      start = semicolon + 1;
    }
  }
  out->offsets.push_back(static_cast<std::uint32_t>(out->values.size()));
}

inline std::string FileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

}  // namespace merge::csv
