#include "brdfmix/io/database.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/io/builtin_database.h"
#include "brdfmix/io/merl_io.h"
#include "brdfmix/io/nbrdf.h"

namespace fs = std::filesystem;

namespace brdfmix {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

FileStamp stamp_of(const fs::path& p) {
  FileStamp s;
  s.path = p.u8string();
  std::error_code ec;
  s.size = fs::file_size(p, ec);
  if (ec) throw IoError("cannot read '" + s.path + "': " + ec.message());
  const auto t = fs::last_write_time(p, ec);
  if (ec) throw IoError("cannot read '" + s.path + "': " + ec.message());
  s.mtime_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  return s;
}

Database open_folder(const fs::path& dir) {
  const std::string shown = dir.u8string();
  std::vector<fs::path> merl_files, nbrdf_files;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw IoError("cannot read the folder '" + shown + "': " + ec.message());
  for (const auto& entry : it) {
    const std::string ext = lower(entry.path().extension().u8string());
    if (ext == ".binary") merl_files.push_back(entry.path());
    if (ext == ".h5") nbrdf_files.push_back(entry.path());
  }
  if (!merl_files.empty() && !nbrdf_files.empty())
    throw FormatError("the folder '" + shown +
                      "' mixes MERL .binary files and NBRDF .h5 networks; keep one kind per folder");
  if (merl_files.empty() && nbrdf_files.empty())
    throw FormatError("the folder '" + shown +
                      "' has no materials: expected MERL .binary files or NBRDF .h5 + .json networks "
                      "(or use the database 'builtin')");
  const bool merl = !merl_files.empty();
  auto& files = merl ? merl_files : nbrdf_files;
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename().u8string() < b.filename().u8string(); });
  std::vector<MaterialPtr> materials;
  std::vector<FileStamp> stamps;
  for (const auto& f : files) {
    materials.push_back(merl ? open_merl_material(f.u8string()) : open_nbrdf_material(f.u8string()));
    stamps.push_back(stamp_of(f));
    if (!merl) {  // the architecture file is part of the material's content
      fs::path json = f;
      json.replace_extension(".json");
      stamps.push_back(stamp_of(json));
    }
  }
  return Database(merl ? "merl" : "nbrdf", fs::absolute(dir).u8string(), std::move(materials), std::move(stamps));
}

}  // namespace

Database::Database(std::string kind, std::string path, std::vector<MaterialPtr> materials,
                   std::vector<FileStamp> stamps)
    : kind_(std::move(kind)), path_(std::move(path)), materials_(std::move(materials)), stamps_(std::move(stamps)) {
  for (const auto& m : materials_) {
    if (index_of(m->name()) >= 0)
      throw FormatError("database '" + path_ + "' has two materials named '" + m->name() + "'");
    names_.push_back(m->name());
  }
}

Database Database::open(const std::string& path_or_builtin) {
  if (path_or_builtin == "builtin") {
    auto materials = builtin_materials();
    std::vector<FileStamp> stamps;
    for (const auto& m : materials) stamps.push_back(FileStamp{"builtin:" + m->name(), 0, 0});
    return Database("builtin", "builtin", std::move(materials), std::move(stamps));
  }
  if (path_or_builtin.rfind("builtin:", 0) == 0) {
    const std::string count = path_or_builtin.substr(8);
    std::size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(count, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (count.empty() || used != count.size())
      throw InvalidArgument("database '" + path_or_builtin +
                            "': 'builtin:N' needs a whole number of materials N, e.g. 'builtin:1000'");
    auto materials = builtin_random_materials(n);
    std::vector<FileStamp> stamps;
    for (const auto& m : materials) stamps.push_back(FileStamp{path_or_builtin + ":" + m->name(), 0, 0});
    return Database("builtin", path_or_builtin, std::move(materials), std::move(stamps));
  }
  const fs::path p = fs::u8path(path_or_builtin);
  std::error_code ec;
  const auto status = fs::status(p, ec);
  if (ec || !fs::exists(status))
    throw IoError("no such database '" + path_or_builtin +
                  "': give a folder of MERL .binary files, a folder of NBRDF networks, a single file, or 'builtin'");
  if (fs::is_directory(status)) return open_folder(p);
  // A single file is a database of one material.
  const std::string ext = lower(p.extension().u8string());
  MaterialPtr m;
  std::vector<FileStamp> stamps{stamp_of(p)};
  if (ext == ".binary") {
    m = open_merl_material(p.u8string());
  } else if (ext == ".h5") {
    m = open_nbrdf_material(p.u8string());
    fs::path json = p;
    json.replace_extension(".json");
    stamps.push_back(stamp_of(json));
  } else {
    throw FormatError("'" + path_or_builtin + "' is neither a MERL .binary file nor an NBRDF .h5 network");
  }
  return Database(ext == ".binary" ? "merl" : "nbrdf", fs::absolute(p).u8string(), {m}, std::move(stamps));
}

const MaterialPtr& Database::material(std::size_t index) const {
  if (index >= materials_.size())
    throw InvalidArgument("material index " + std::to_string(index) + " out of range: the database has " +
                          std::to_string(materials_.size()) + " materials");
  return materials_[index];
}

const MaterialPtr& Database::material(const std::string& name) const {
  const std::ptrdiff_t i = index_of(name);
  if (i < 0) {
    const std::string near = closest_name(name, names_);
    throw InvalidArgument("no material named '" + name + "' in '" + path_ + "'" +
                          (near.empty() ? std::string() : "; did you mean '" + near + "'?"));
  }
  return materials_[std::size_t(i)];
}

std::ptrdiff_t Database::index_of(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : std::ptrdiff_t(it - names_.begin());
}

void Database::slice_base(const SliceSpec& spec, float* out, uint8_t* valid, const ProgressCallback& progress) const {
  if (!spec.is_native() && (spec.resolution < 2 || spec.resolution > 4096))
    throw InvalidArgument("uniform slice resolution must be between 2 and 4096, got " +
                          std::to_string(spec.resolution));
  const std::size_t h = spec.features(), pixels = std::size_t(spec.rows()) * spec.cols();
  const std::size_t n = materials_.size();
  const std::size_t batch = std::max<std::size_t>(1, worker_count());
  for (std::size_t first = 0; first < n; first += batch) {
    report_progress(progress, double(first) / double(n), "slices: " + materials_[first]->name());
    const std::size_t count = std::min(batch, n - first);
    parallel_for(
        count,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            const std::size_t i = first + k;
            const SlicePlane plane = materials_[i]->slice_plane();
            // A material with no valid sample in the plane would enter the atlas as a black slice
            // (and two of them as "identical slices"): name it instead.
            if (std::none_of(plane.valid.begin(), plane.valid.end(), [](uint8_t v) { return v != 0; }))
              throw FormatError("material '" + materials_[i]->name() + "' ('" + materials_[i]->source() +
                                "') has no valid sample in the phi_d = 90 deg plane the slices are cut from "
                                "(every value negative, NaN, infinite or beyond float32's range): it is not a "
                                "usable measurement; remove it from the database");
            const ImageSlice s = make_image_slice(plane, spec);
            std::copy(s.rgb.begin(), s.rgb.end(), out + i * h);
            if (valid) std::copy(s.valid.begin(), s.valid.end(), valid + i * pixels);
          }
        },
        1);
  }
  report_progress(progress, 1.0, "slices done");
}

std::string closest_name(const std::string& wanted, const std::vector<std::string>& names) {
  const std::string w = lower(wanted);
  std::string best;
  std::size_t best_cost = std::size_t(-1);
  for (const auto& candidate : names) {
    const std::string c = lower(candidate);
    // Levenshtein distance, one row at a time.
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= w.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (w[i - 1] == c[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    if (row[c.size()] < best_cost) {
      best_cost = row[c.size()];
      best = candidate;
    }
  }
  return best;
}

}  // namespace brdfmix
