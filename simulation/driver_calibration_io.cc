// The calibration's per-vehicle CSV (the report and the cache file) and the cache itself
// (driver_calibration.h).
#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "simulation/driver_calibration.h"
#include "utilities/file_io.h"
#include "utilities/seeds.h"

namespace merge {
namespace {

constexpr const char* kHeader =
    "recording_id,track_id,status,v_des_mps,time_headway_s,min_gap_m,a_max_mps2,"
    "comfortable_decel_mps2,reaction_delay_s,frames,leader_share,position_rmse_m,spacing_error,"
    "lane_changes";

// Doubles as the shortest text that reads back to the same value: a cached calibration drives
// exactly as a fresh one.
std::string Exact(double value) { return fmt::format("{}", value); }

std::vector<std::string> SplitOn(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream stream(text);
  while (std::getline(stream, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

CalibrationStatus ParseStatus(const std::string& text) {
  for (const CalibrationStatus status :
       {CalibrationStatus::kFitted, CalibrationStatus::kTooShort, CalibrationStatus::kErratic,
        CalibrationStatus::kOffRoad}) {
    if (text == ToString(status)) return status;
  }
  throw std::invalid_argument("status '" + text + "'");
}

std::uint64_t HashFile(std::uint64_t hash, const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read it for the calibration key");
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    hash = StableHashAppend(hash,
                            std::string_view(buffer.data(), static_cast<std::size_t>(in.gcount())));
  }
  return hash;
}

// One track's row of the file.
std::string CsvRow(int recording_id, const CalibratedDriver& d);

}  // namespace

void WriteCalibrationCsv(const DriverCalibration& calibration, const std::filesystem::path& file) {
  WriteCalibrationCsv(std::vector<const DriverCalibration*>{&calibration}, file);
}

void WriteCalibrationCsv(const std::vector<const DriverCalibration*>& calibrations,
                         const std::filesystem::path& file) {
  std::string text = std::string(kHeader) + "\n";
  for (const DriverCalibration* calibration : calibrations) {
    for (const CalibratedDriver& d : calibration->drivers) {
      text += CsvRow(calibration->recording_id, d);
    }
  }
  WriteFileAtomically(file, text);
}

namespace {

std::string CsvRow(int recording_id, const CalibratedDriver& d) {
  std::string changes;
  for (const RecordedLaneChange& c : d.lane_changes) {
    changes += fmt::format("{}{}>{}@{}/{}+{}", changes.empty() ? "" : ";", c.from_lane, c.to_lane,
                           c.start_frame, c.cross_frame, Exact(c.duration));
  }
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", recording_id, d.track_id,
                     ToString(d.status), Exact(d.idm.v_des), Exact(d.idm.tau), Exact(d.idm.d_min),
                     Exact(d.idm.a_max), Exact(-d.idm.a_min), Exact(d.reaction_delay), d.frames,
                     Exact(d.leader_share), Exact(d.position_rmse), Exact(d.spacing_error),
                     changes);
}

}  // namespace

DriverCalibration ReadCalibrationCsv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the calibration file");
  std::string line;
  if (!std::getline(in, line) || line != kHeader) {
    throw std::runtime_error(file.string() + ":1: not a calibration file (header)");
  }
  DriverCalibration calibration;
  std::size_t number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    try {
      const std::vector<std::string> f = SplitOn(line, ',');
      if (f.size() != 14) throw std::invalid_argument("expected 14 fields");
      CalibratedDriver d;
      calibration.recording_id = std::stoi(f[0]);
      d.track_id = std::stoi(f[1]);
      d.status = ParseStatus(f[2]);
      d.idm.v_des = std::stod(f[3]);
      d.idm.tau = std::stod(f[4]);
      d.idm.d_min = std::stod(f[5]);
      d.idm.a_max = std::stod(f[6]);
      d.idm.a_min = -std::stod(f[7]);
      d.idm.delta = 4.0;
      d.idm.clip_desired_gap = true;
      d.reaction_delay = std::stod(f[8]);
      d.frames = std::stoi(f[9]);
      d.leader_share = std::stod(f[10]);
      d.position_rmse = std::stod(f[11]);
      d.spacing_error = std::stod(f[12]);
      if (!f[13].empty()) {
        for (const std::string& item : SplitOn(f[13], ';')) {
          RecordedLaneChange c;
          char gt = 0, at = 0, slash = 0, plus = 0;
          std::istringstream s(item);
          s >> c.from_lane >> gt >> c.to_lane >> at >> c.start_frame >> slash >> c.cross_frame >>
              plus;
          std::string duration;
          s >> duration;
          if (!s.eof() || gt != '>' || at != '@' || slash != '/' || plus != '+') {
            throw std::invalid_argument("lane change '" + item + "'");
          }
          c.duration = std::stod(duration);
          d.lane_changes.push_back(c);
        }
      }
      if (d.fitted() && !d.idm.IsValid()) throw std::invalid_argument("invalid parameters");
      calibration.drivers.push_back(d);
    } catch (const std::exception& error) {
      throw std::runtime_error(fmt::format("{}:{}: {}", file.string(), number, error.what()));
    }
  }
  return calibration;
}

static void WriteCalibrationResiduals(const DriverCalibration& calibration,
                                      const std::filesystem::path& file) {
  std::string text = "track_id,first_frame,residual_mps2\n";
  for (const CalibratedDriver& d : calibration.drivers) {
    text += fmt::format("{},{},", d.track_id, d.first_frame);
    for (std::size_t k = 0; k < d.residual.size(); ++k) {
      text += fmt::format("{}{}", k == 0 ? "" : " ", d.residual[k]);
    }
    text += "\n";
  }
  WriteFileAtomically(file, text);
}

static void ReadCalibrationResiduals(const std::filesystem::path& file,
                                     DriverCalibration* calibration) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line) || line != "track_id,first_frame,residual_mps2") {
    throw std::runtime_error(file.string() + ":1: not a calibration residual file");
  }
  std::size_t number = 1;
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> f = SplitOn(line, ',');
    CalibratedDriver* driver = nullptr;
    try {
      if (f.size() != 3) throw std::invalid_argument("expected 3 fields");
      const int track = std::stoi(f[0]);
      for (CalibratedDriver& d : calibration->drivers) driver = d.track_id == track ? &d : driver;
      if (driver == nullptr) throw std::invalid_argument("a track the calibration does not have");
      driver->first_frame = std::stoi(f[1]);
      driver->residual.clear();
      std::istringstream values(f[2]);
      std::string value;
      while (values >> value) driver->residual.push_back(std::stof(value));
    } catch (const std::exception& error) {
      throw std::runtime_error(fmt::format("{}:{}: {}", file.string(), number, error.what()));
    }
  }
}

std::string CalibrationKey(const std::filesystem::path& tracks_file,
                           const std::filesystem::path& map_file) {
  std::uint64_t hash = StableHash(fmt::format("calibration v{}", kCalibrationVersion));
  hash = HashFile(hash, tracks_file);
  hash = HashFile(hash, map_file);
  return fmt::format("{:016x}", hash);
}

std::shared_ptr<const DriverCalibration> LoadOrCalibrateDrivers(
    const std::filesystem::path& tracks_file, const std::filesystem::path& map_file,
    const Recording& recording, const Road& road) {
  const std::string key = CalibrationKey(tracks_file, map_file);
  const std::filesystem::path folder = tracks_file.parent_path().parent_path() / "calibration";
  const std::filesystem::path file =
      folder / fmt::format("{:02d}_{}.csv", recording.meta().recording_id, key);
  const std::filesystem::path residuals =
      folder / fmt::format("{:02d}_{}_residuals.csv", recording.meta().recording_id, key);
  std::error_code ignored;
  if (std::filesystem::exists(file, ignored) && std::filesystem::exists(residuals, ignored)) {
    try {
      auto cached = std::make_shared<DriverCalibration>(ReadCalibrationCsv(file));
      ReadCalibrationResiduals(residuals, cached.get());
      cached->key = key;
      cached->recording_id = recording.meta().recording_id;
      return cached;
    } catch (const std::runtime_error&) {
      // A damaged cache file is fitted again and replaced.
    }
  }
  auto calibration = std::make_shared<DriverCalibration>(CalibrateDrivers(recording, road));
  calibration->key = key;
  try {
    std::filesystem::create_directories(folder);
    WriteCalibrationResiduals(*calibration, residuals);
    WriteCalibrationCsv(*calibration, file);
    // What is used is what the files hold: a later run that reads them drives the same.
    auto reread = std::make_shared<DriverCalibration>(ReadCalibrationCsv(file));
    ReadCalibrationResiduals(residuals, reread.get());
    reread->key = key;
    reread->recording_id = calibration->recording_id;
    return reread;
  } catch (const std::exception&) {
    return calibration;  // a read-only dataset folder: no cache, the same fit every time
  }
}

}  // namespace merge
