// A CSV table read in pieces on several threads (CsvReadOptions) gives what the one-thread read
// gives, bit for bit, and the same error — the first in file order, same "SOURCE:LINE: problem" —
// wherever the piece boundaries fall: min_piece_bytes = 1 and up to one thread per line put a
// boundary before almost every line, so every error, comment, blank line, CRLF and missing final
// newline of the texts below sits right at a boundary for some thread count.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "io_test_util.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::IoData;
using test::ScratchDir;
using test::Slurp;
using test::Spit;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr const char* kSource = "piece.csv";

// Every bit of every number read, or the error: two outcomes are equal only if the samples are
// identical bit for bit (sign of zero included) or the messages are the same.
void Append(std::string* out, double value) {
  char hex[20];
  std::snprintf(hex, sizeof hex, "%016llx ", static_cast<unsigned long long>(Bits(value)));
  *out += hex;
}
template <typename Scalar>
void Append(std::string* out, const Eigen::Matrix<Scalar, 3, 1>& v) {
  for (int k = 0; k < 3; ++k) Append(out, v[k]);
}
std::string Bytes(const std::vector<ImuSample>& imu) {
  std::string out = "imu " + std::to_string(imu.size()) + ": ";
  for (const ImuSample& s : imu) {
    Append(&out, s.time_s);
    Append(&out, s.dtheta_b_rad);
    Append(&out, s.dvel_b_mps);
  }
  return out;
}
std::string Bytes(const LdvSeries& ldv) {
  std::string out = "ldv mode " + std::to_string(static_cast<int>(ldv.mode)) + " " + std::to_string(ldv.samples.size()) + ": ";
  for (const LdvSample& s : ldv.samples) {
    Append(&out, s.time_s);
    if (ldv.mode == LdvMode::kFrequencies) {  // only the mode's fields are held (measurements.h)
      Append(&out, s.f1_hz);
      Append(&out, s.f2_hz);
    } else {
      Append(&out, s.speed_mps);
    }
  }
  return out;
}
std::string Bytes(const std::vector<GnssSample>& gnss) {
  std::string out = "gnss " + std::to_string(gnss.size()) + ": ";
  for (const GnssSample& s : gnss) {
    Append(&out, s.time_s);
    Append(&out, s.lat_rad);
    Append(&out, s.lon_rad);
    Append(&out, s.height_m);
    Append(&out, s.sigma_enu_m);
  }
  return out;
}
std::string Bytes(const std::vector<TruthSample>& truth) {
  std::string out = "truth " + std::to_string(truth.size()) + ": ";
  for (const TruthSample& s : truth) {
    Append(&out, s.time_s);
    Append(&out, s.lat_rad);
    Append(&out, s.lon_rad);
    Append(&out, s.height_m);
    Append(&out, s.v_n_mps);
    Append(&out, s.roll_rad);
    Append(&out, s.pitch_rad);
    Append(&out, s.yaw_rad);
  }
  return out;
}

template <typename Parse>
std::string Outcome(const Parse& parse) {
  try {
    return Bytes(parse());
  } catch (const InputError& error) {
    return std::string("error: ") + error.what();
  }
}

// One of the four CSV files: its parser with the options given.
struct Format {
  const char* name;
  std::string header;
  int fields;
  std::function<std::string(const std::string& text, const CsvReadOptions& options)> parse;
};

std::vector<Format> Formats() {
  return {
      {"imu", "time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps", 7,
       [](const std::string& text, const CsvReadOptions& options) {
         return Outcome([&] { return ParseImuCsv(text, kSource, ImuAxes::kFRD, options); });
       }},
      {"ldv", "time_s,f1_hz,f2_hz", 3,
       [](const std::string& text, const CsvReadOptions& options) {
         return Outcome([&] { return ParseLdvCsv(text, kSource, options); });
       }},
      {"gnss", "time_s,lat_deg,lon_deg,height_m,sigma_e_m,sigma_n_m,sigma_u_m", 7,
       [](const std::string& text, const CsvReadOptions& options) {
         return Outcome([&] { return ParseGnssCsv(text, kSource, Eigen::Vector3d(0.1, 0.2, 0.3), options); });
       }},
      {"truth", "time_s,lat_deg,lon_deg,height_m,vel_e_mps,vel_n_mps,vel_u_mps,roll_deg,pitch_deg,yaw_deg", 10,
       [](const std::string& text, const CsvReadOptions& options) {
         return Outcome([&] { return ParseTruthCsv(text, kSource, options); });
       }},
  };
}

CsvReadOptions Pieces(int num_threads, std::size_t min_piece_bytes = 1) {
  CsvReadOptions options;
  options.num_threads = num_threads;
  options.min_piece_bytes = min_piece_bytes;
  return options;
}

int Lines(const std::string& text) { return 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// Parses `text` with one thread, then in 2, 3, 4 pieces, in pieces of about two lines, and in
// about one piece per line (more threads than lines, too), and expects the same outcome each
// time. Returns the one-thread outcome. (Not every count up to one per line: each parse starts
// its threads, and on a loaded machine that made this test take a minute.)
std::string ExpectSameForEveryPieceCount(const Format& format, const std::string& text, const std::string& what) {
  const std::string sequential = format.parse(text, Pieces(1));
  const int lines = Lines(text);
  const std::pair<int, std::size_t> cases[] = {{2, 1}, {3, 1}, {4, 1}, {lines / 2, 1}, {lines, 1}, {lines + 2, 1}, {3, 40}};
  for (const auto& [threads, min_piece_bytes] : cases) {
    EXPECT_EQ(format.parse(text, Pieces(threads, min_piece_bytes)), sequential)
        << format.name << ", " << what << ", num_threads " << threads << ", min_piece_bytes " << min_piece_bytes
        << "\n--- text ---\n" << text;
    if (::testing::Test::HasFailure()) return sequential;
  }
  return sequential;
}

// A valid row of `fields` numbers at time `time_s`, all in range for every schema.
std::string Row(int fields, double time_s, std::mt19937_64* engine) {
  std::uniform_real_distribution<double> small(0.5, 9.5);  // > 0, a valid latitude and frequency
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", time_s);
  std::string row = buffer;
  for (int i = 1; i < fields; ++i) {
    std::snprintf(buffer, sizeof buffer, ",%.17g", small(*engine));
    row += buffer;
  }
  return row;
}

// A table of `rows` rows with a comment, a blank line and a whitespace line among them.
std::vector<std::string> TableLines(const Format& format, int rows) {
  std::mt19937_64 engine(7);
  std::vector<std::string> lines{format.header};
  for (int i = 0; i < rows; ++i) {
    if (i == 3) lines.push_back("# a comment between rows");
    if (i == 5) lines.push_back("");
    if (i == 6) lines.push_back(" \t ");
    lines.push_back(Row(format.fields, 1000.0 + 0.25 * i, &engine));
  }
  return lines;
}

// How the lines are joined: LF or CRLF, with or without a final newline, with or without a BOM.
struct Layout {
  const char* name;
  const char* eol;
  bool final_newline;
  bool bom;
};
constexpr Layout kLayouts[] = {
    {"LF", "\n", true, false},
    {"LF, no final newline", "\n", false, false},
    {"CRLF, BOM", "\r\n", true, true},
    {"CRLF, no final newline", "\r\n", false, false},
};

std::string Join(const std::vector<std::string>& lines, const Layout& layout) {
  std::string text = layout.bom ? "\xEF\xBB\xBF" : "";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text += lines[i];
    if (i + 1 < lines.size() || layout.final_newline) text += layout.eol;
  }
  return text;
}

constexpr int kRows = 12;

TEST(CsvPieces, GoodTablesReadTheSameInEveryLayout) {
  for (const Format& format : Formats()) {
    for (const Layout& layout : kLayouts) {
      const std::string sequential = ExpectSameForEveryPieceCount(format, Join(TableLines(format, kRows), layout), layout.name);
      EXPECT_THAT(sequential, StartsWith(std::string(format.name))) << sequential;  // read, not an error
      EXPECT_THAT(sequential, HasSubstr(" " + std::to_string(kRows) + ": ")) << sequential;
    }
  }
}

// Each kind of bad row, put on every data line in turn: the error of the first bad line in file
// order, at that line, for every thread count — also when the bad row is the first of a piece and
// its problem is the time order with the last row of the piece before.
TEST(CsvPieces, ABadRowAnywhereGivesTheSequentialError) {
  struct Spoil {
    const char* name;
    std::function<std::string(const std::string& row, const std::string& previous_row)> make;
    const char* problem;  // part of the message
  };
  const auto time_of = [](const std::string& row) { return row.substr(0, row.find(',')); };
  const std::vector<Spoil> spoils = {
      {"not a number", [](const std::string& row, const std::string&) { return row + "x"; }, "is not a number"},
      {"missing field", [](const std::string& row, const std::string&) { return row.substr(0, row.rfind(',')); },
       "fields"},
      {"empty field",
       [](const std::string& row, const std::string&) {
         const std::size_t first = row.find(',');
         return row.substr(0, first + 1) + row.substr(row.find(',', first + 1));
       },
       "is empty"},
      {"same time as previous",
       [&](const std::string& row, const std::string& previous) { return time_of(previous) + row.substr(row.find(',')); },
       "is not after previous"},
      {"time going back",
       [](const std::string& row, const std::string&) { return "999" + row.substr(row.find(',')); },
       "is not after previous"},
      {"byte-order mark inside the file", [](const std::string& row, const std::string&) { return "\xEF\xBB\xBF" + row; },
       "is not a number"},
  };
  for (const Format& format : Formats()) {
    // gnss.csv has the shape of imu.csv (7 columns) and the value rules of truth.csv.
    if (format.name == std::string("gnss")) continue;
    const std::vector<std::string> good = TableLines(format, kRows);
    for (const Spoil& spoil : spoils) {
      for (std::size_t line = 2; line < good.size(); ++line) {
        if (good[line].empty() || good[line][0] == '#' || good[line][0] == ' ') continue;
        std::size_t previous = line - 1;
        while (previous > 0 && (good[previous].empty() || good[previous][0] == '#' || good[previous][0] == ' ')) --previous;
        if (previous == 0 && std::string(spoil.name).find("time") != std::string::npos) continue;  // first row: no order
        std::vector<std::string> lines = good;
        lines[line] = spoil.make(good[line], good[previous]);
        // A second bad row further on: the first one must still win.
        if (line + 1 < lines.size()) lines.back() += ",1";
        // CRLF without a final newline: the ending of each line, and of the last, matter.
        for (const Layout& layout : {kLayouts[3]}) {
          const std::string what = std::string(spoil.name) + " on line " + std::to_string(line + 1) + ", " + layout.name;
          const std::string error = ExpectSameForEveryPieceCount(format, Join(lines, layout), what);
          EXPECT_THAT(error, StartsWith("error: " + std::string(kSource) + ":" + std::to_string(line + 1) + ": ")) << what;
          EXPECT_THAT(error, HasSubstr(spoil.problem)) << what;
        }
      }
    }
  }
}

// Rows turned into comments or blank lines around a boundary: the time order still runs from the
// last row before them to the first row after, across any number of rowless pieces.
TEST(CsvPieces, TimeOrderRunsAcrossRowlessPieces) {
  for (const Format& format : Formats()) {
    std::vector<std::string> lines = TableLines(format, kRows);
    const std::size_t last = lines.size() - 1;
    for (std::size_t i = last - 5; i < last; ++i) lines[i] = (i % 2 == 0) ? "# commented out" : "   ";
    const std::string good = ExpectSameForEveryPieceCount(format, Join(lines, kLayouts[0]), "rows commented out");
    EXPECT_THAT(good, HasSubstr(" " + std::to_string(kRows - 5) + ": ")) << good;
    // The row after the comments now goes back in time, to before the last row read.
    lines[last] = "1000" + lines[last].substr(lines[last].find(','));
    const std::string error = ExpectSameForEveryPieceCount(format, Join(lines, kLayouts[0]), "time back after comments");
    EXPECT_THAT(error, StartsWith("error: " + std::string(kSource) + ":" + std::to_string(last + 1) +
                                  ": time 1000 s is not after previous"))
        << error;
  }
}

// "no data rows" only if no piece has one, at the line after the last line of the file.
TEST(CsvPieces, NoDataRowsOnlyIfNoPieceHasOne) {
  for (const Format& format : Formats()) {
    std::vector<std::string> lines{format.header};
    for (int i = 0; i < 10; ++i) lines.push_back(i % 3 == 1 ? "" : "# only comments and blank lines");
    for (const Layout& layout : kLayouts) {
      const std::string error = ExpectSameForEveryPieceCount(format, Join(lines, layout), layout.name);
      EXPECT_EQ(error, "error: " + std::string(kSource) + ":12: no data rows (header only)")
          << layout.name;
    }
    // One row at the very end (in the last piece) is enough.
    std::mt19937_64 engine(1);
    lines.push_back(Row(format.fields, 5.0, &engine));
    EXPECT_THAT(ExpectSameForEveryPieceCount(format, Join(lines, kLayouts[0]), "one row at the end"),
                StartsWith(std::string(format.name) + " "));
  }
}

// The bad-input corpus of tests/data/io: each file read in pieces gives its one-thread outcome.
TEST(CsvPieces, BadInputCorpusGivesTheSequentialOutcome) {
  const std::vector<Format> formats = Formats();
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(IoData(""))) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".csv") continue;
    for (const Format& format : formats) {
      if (name.rfind(std::string(format.name) + "_", 0) != 0) continue;
      ExpectSameForEveryPieceCount(format, Slurp(entry.path().string()), name);
      ++files;
    }
  }
  EXPECT_GE(files, 20);  // the corpus is there
}

// The default piece size through the path readers: a file of several pieces, read with 1, 2 and 3
// threads, good and with a bad row at the first row of the second half (where two pieces meet).
TEST(CsvPieces, BigFileAtTheDefaultPieceSize) {
  const CsvReadOptions defaults;
  std::mt19937_64 engine(3);
  std::string text = Formats()[0].header + "\n";
  const std::size_t target_bytes = 3 * defaults.min_piece_bytes + 1000;
  for (int i = 0; text.size() < target_bytes; ++i) text += Row(7, 1.0 + 0.01 * i, &engine) + "\n";
  ScratchDir dir;
  const std::string path = dir.File("imu.csv");
  Spit(path, text);
  const auto read = [&](int threads) {
    CsvReadOptions options;
    options.num_threads = threads;
    return Outcome([&] { return ReadImuCsv(path, ImuAxes::kRFU, options); });
  };
  const std::string sequential = read(1);
  ASSERT_THAT(sequential, StartsWith("imu "));
  for (const int threads : {2, 3}) EXPECT_EQ(read(threads), sequential) << "num_threads " << threads;

  // The first row starting in the second half of the rows: where two pieces meet.
  const std::size_t rows_begin = text.find('\n') + 1;
  const std::size_t middle = text.find('\n', rows_begin + (text.size() - rows_begin) / 2) + 1;
  const std::size_t comma = text.find(',', middle);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(middle), '\n'));
  text.replace(middle, comma - middle, "0.5");  // before every earlier time
  Spit(path, text);
  const std::string error = read(1);
  EXPECT_THAT(error, StartsWith("error: " + path + ":" + std::to_string(line) + ": time 0.5 s is not after previous"));
  for (const int threads : {2, 3}) EXPECT_EQ(read(threads), error) << "num_threads " << threads;
}

}  // namespace
}  // namespace ldvcal
