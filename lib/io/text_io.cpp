#include "text_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "ldvcal/core/error.h"

namespace ldvcal::io_internal {
namespace {

// How far ToFileUnit looks on either side of si / unit_to_si. The division and the reader's
// multiplication each round once, so an exact preimage, if there is one, lies within about two
// ulps; four leaves margin.
constexpr int kRoundTripSearchUlps = 4;

std::string ErrnoText(int error) { return std::strerror(error); }

}  // namespace

FileText::~FileText() {
  if (mapped_ != nullptr) ::munmap(const_cast<char*>(mapped_), mapped_size_);
}

FileText::FileText(FileText&& other) noexcept
    : mapped_(std::exchange(other.mapped_, nullptr)),
      mapped_size_(std::exchange(other.mapped_size_, 0)),
      read_(std::move(other.read_)) {}

FileText& FileText::operator=(FileText&& other) noexcept {
  if (this != &other) {
    if (mapped_ != nullptr) ::munmap(const_cast<char*>(mapped_), mapped_size_);
    mapped_ = std::exchange(other.mapped_, nullptr);
    mapped_size_ = std::exchange(other.mapped_size_, 0);
    read_ = std::move(other.read_);
  }
  return *this;
}

FileText ReadWholeFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError::In(path, "cannot open: " + ErrnoText(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || S_ISDIR(info.st_mode)) {
    const int error = S_ISDIR(info.st_mode) ? EISDIR : errno;
    ::close(fd);
    throw InputError::In(path, "cannot read: " + ErrnoText(error));
  }
  FileText text;
  if (S_ISREG(info.st_mode) && info.st_size > 0) {
    const std::size_t size = static_cast<std::size_t>(info.st_size);
    // MAP_POPULATE: the kernel maps every page of the (cached) file at once instead of one fault
    // per page as the parser walks it.
    void* mapped = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (mapped != MAP_FAILED) {
      ::close(fd);
      text.mapped_ = static_cast<const char*>(mapped);
      text.mapped_size_ = size;
      return text;
    }
    // No mapping to be had (e.g. a file system without mmap): read it as any other file.
  }
  std::string& buffer = text.read_;
  // One byte more than the size, so that the read reaching end-of-file needs no reallocation.
  buffer.resize(static_cast<std::size_t>(std::max<off_t>(info.st_size, 0)) + 1);
  std::size_t filled = 0;
  for (;;) {
    if (filled == buffer.size()) buffer.resize(2 * buffer.size());  // the file grew while we read
    const ssize_t got = ::read(fd, buffer.data() + filled, buffer.size() - filled);
    if (got < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      ::close(fd);
      throw InputError::In(path, "cannot read: " + ErrnoText(error));
    }
    if (got == 0) break;
    filled += static_cast<std::size_t>(got);
  }
  ::close(fd);
  buffer.resize(filled);
  return text;
}

std::string_view Trim(std::string_view s) {
  std::size_t begin = 0;
  std::size_t end = s.size();
  while (begin < end && (s[begin] == ' ' || s[begin] == '\t')) ++begin;
  while (end > begin && (s[end - 1] == ' ' || s[end - 1] == '\t')) --end;
  return s.substr(begin, end - begin);
}

LineCursor::LineCursor(std::string_view text, char comment) : text_(text), comment_(comment) {
  constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
  if (text_.substr(0, kUtf8Bom.size()) == kUtf8Bom) position_ = kUtf8Bom.size();
}

LineCursor::LineCursor(std::string_view text, char comment, long first_line_number)
    : text_(text), line_number_(first_line_number - 1), comment_(comment) {}

bool LineCursor::Next(std::string_view* line, long* line_number) {
  while (position_ < text_.size()) {
    const char* begin = text_.data() + position_;
    const std::size_t left = text_.size() - position_;
    const void* newline = std::memchr(begin, '\n', left);
    const std::size_t length =
        newline != nullptr ? static_cast<std::size_t>(static_cast<const char*>(newline) - begin) : left;
    position_ += length + (newline != nullptr ? 1 : 0);
    ++line_number_;
    std::string_view candidate(begin, length);
    if (!candidate.empty() && candidate.back() == '\r') candidate.remove_suffix(1);
    const std::string_view trimmed = Trim(candidate);
    if (trimmed.empty() || (comment_ != '\0' && trimmed.front() == comment_)) continue;
    *line = candidate;
    *line_number = line_number_;
    return true;
  }
  return false;
}

std::size_t LineCursor::RemainingLineBound() const {
  // memchr runs on vector instructions; std::count over chars here did not (measured 4x slower).
  std::size_t lines = 1;
  const char* p = text_.data() + position_;
  const char* const end = text_.data() + text_.size();
  while (p < end) {
    const void* newline = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
    if (newline == nullptr) break;
    ++lines;
    p = static_cast<const char*>(newline) + 1;
  }
  return lines;
}

std::string Printable(std::string_view text) {
  constexpr char kHex[] = "0123456789ABCDEF";
  constexpr unsigned char kDelete = 0x7F;
  std::string printable;
  printable.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte != kDelete) {
      printable += c;
    } else {
      printable += "\\x";
      printable += kHex[byte >> 4];
      printable += kHex[byte & 0xF];
    }
  }
  return printable;
}

NumberStatus ParseDouble(std::string_view field, double* value) {
  if (field.empty()) return NumberStatus::kEmpty;
  const char* first = field.data();
  const char* last = field.data() + field.size();
  // from_chars takes '-' but not '+'; some writers (printf "%+e") emit it.
  if (*first == '+' && field.size() > 1 && first[1] != '-' && first[1] != '+') ++first;
  double parsed = 0.0;
  const auto [end, error] = std::from_chars(first, last, parsed);
  if (error == std::errc::result_out_of_range) return NumberStatus::kNotFinite;
  if (error != std::errc() || end != last) return NumberStatus::kNotANumber;
  if (!std::isfinite(parsed)) return NumberStatus::kNotFinite;
  *value = parsed;
  return NumberStatus::kOk;
}

char* FormatDouble(char* first, double value) {
  return std::to_chars(first, first + kMaxDoubleChars, value).ptr;
}

char* FormatFloat(char* first, float value) {
  char* const end = std::to_chars(first, first + kMaxDoubleChars, value).ptr;
  double read = 0.0;
  std::from_chars(first, end, read);
  if (static_cast<float>(read) == value || !std::isfinite(value)) return end;
  return FormatDouble(first, static_cast<double>(value));
}

std::string FormatDouble(double value) {
  char buffer[kMaxDoubleChars];
  return std::string(buffer, FormatDouble(buffer, value));
}

double ToFileUnit(double si, double unit_to_si) {
  const double start = si / unit_to_si;
  if (!std::isfinite(start) || start * unit_to_si == si) return start;
  double up = start;
  double down = start;
  for (int step = 0; step < kRoundTripSearchUlps; ++step) {
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    if (up * unit_to_si == si) return up;
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
    if (down * unit_to_si == si) return down;
  }
  return start;  // no double maps exactly onto si; the reader gets it back within an ulp
}

std::string FormatInFileUnit(double si, double unit_to_si) {
  const double start = si / unit_to_si;
  std::string best = FormatDouble(ToFileUnit(si, unit_to_si));
  if (!std::isfinite(start)) return best;
  double candidate = start;
  for (int step = 0; step < kRoundTripSearchUlps; ++step) {
    candidate = std::nextafter(candidate, -std::numeric_limits<double>::infinity());
  }
  for (int step = -kRoundTripSearchUlps; step <= kRoundTripSearchUlps; ++step) {
    if (candidate * unit_to_si == si) {
      std::string text = FormatDouble(candidate);
      if (text.size() < best.size()) best = std::move(text);
    }
    candidate = std::nextafter(candidate, std::numeric_limits<double>::infinity());
  }
  return best;
}

}  // namespace ldvcal::io_internal
