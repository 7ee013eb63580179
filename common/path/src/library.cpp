#include "avf/path/library.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "avf/core/csv.hpp"
#include "avf/core/config.hpp"
#include "avf/core/escape.hpp"

namespace avf::path {

namespace fs = std::filesystem;

namespace {

std::function<void(const fs::path&, std::size_t)> g_write_hook;

constexpr const char* kPathSuffix = ".path.json";
constexpr const char* kDemoSuffix = ".demo.csv";
constexpr const char* kTmpPrefix = ".tmp-";

std::string utc_now(const char* format) {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), format, &tm);
  return buf;
}

std::string slug(const std::string& name) {
  std::string s;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (!s.empty() && s.back() != '-') s += '-';
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  if (s.empty()) s = "path";
  return s.substr(0, 40);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void fsync_dir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

nlohmann::json parse_path_json(std::string_view text, const std::string& source) {
  if (text.size() > kMaxPathFileBytes) {
    throw PathError(escaped(source, 240) + ": " + std::to_string(text.size()) + " bytes, more than the " +
                    std::to_string(kMaxPathFileBytes) + " bytes (16 MiB) a path file may have");
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, or out_of_range for a number beyond a double (1e400). nlohmann quotes
    // the last token it read, which may be binary: escaped.
    throw PathError(escaped(source, 240) + ": not a JSON path file: " + escaped(e.what(), 200));
  }
}

nlohmann::json read_path_json(const fs::path& file) {
  const std::string name = escaped(file.string(), 240);
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (!ec && size > kMaxPathFileBytes) {
    throw PathError(name + ": the file has " + std::to_string(size) + " bytes, more than the " +
                    std::to_string(kMaxPathFileBytes) + " bytes (16 MiB) a path file may have");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw PathError(name + ": cannot open file");
  // Read at most one byte past the bound: a file that grows (or is not a regular file)
  // is refused by parse_path_json without being held whole.
  std::string text(std::min<std::size_t>(ec ? kMaxPathFileBytes + 1 : size, kMaxPathFileBytes + 1), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (!ec && text.size() < size) throw PathError(name + ": read failed");
  return parse_path_json(text, file.string());
}

void Library::set_write_hook(std::function<void(const fs::path&, std::size_t)> hook) {
  g_write_hook = std::move(hook);
}

void write_file_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.parent_path() / (std::string(kTmpPrefix) + file.filename().string());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw PathError("cannot write " + tmp.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const std::size_t chunk = std::min<std::size_t>(64 * 1024, text.size() - done);
    const ssize_t n = ::write(fd, text.data() + done, chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw PathError("cannot write " + tmp.string() + ": " + why);
    }
    done += static_cast<std::size_t>(n);
    if (g_write_hook) g_write_hook(file, done);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw PathError("cannot flush " + tmp.string());
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw PathError("cannot rename " + tmp.string() + ": " + ec.message());
  fsync_dir(file.parent_path());
}

std::string demonstration_to_csv(const std::vector<DemoSample>& demo) {
  std::ostringstream os;
  os.precision(17);
  os << "t,x,y,z,ax,ay,az\n";
  for (const auto& d : demo) {
    os << d.t << ',' << d.position.x() << ',' << d.position.y() << ',' << d.position.z() << ','
       << d.axis.x() << ',' << d.axis.y() << ',' << d.axis.z() << '\n';
  }
  return os.str();
}

std::vector<DemoSample> demonstration_from_csv(const fs::path& file) {
  try {
    const auto t = csv::read(file, {"t", "x", "y", "z", "ax", "ay", "az"});
    const std::size_t c[7] = {t.column("t"), t.column("x"), t.column("y"), t.column("z"),
                              t.column("ax"), t.column("ay"), t.column("az")};
    std::vector<DemoSample> demo(t.rows.size());
    for (std::size_t k = 0; k < demo.size(); ++k) {
      const auto& r = t.rows[k];
      demo[k].t = r[c[0]];
      demo[k].position = {r[c[1]], r[c[2]], r[c[3]]};
      demo[k].axis = {r[c[4]], r[c[5]], r[c[6]]};
    }
    return demo;
  } catch (const csv::CsvError& e) {
    throw PathError(e.what());
  }
}

Library::Library(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw PathError("path library " + escaped(dir_.string(), 240) + " is not a usable directory: " + ec.message());
  }
  scan();
}

void Library::scan() {
  records_.clear();
  broken_.clear();
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kTmpPrefix, 0) == 0) {  // left by a crash mid-write: never complete
      std::error_code ec;
      fs::remove(entry.path(), ec);
      continue;
    }
    if (!ends_with(name, kPathSuffix)) continue;
    const std::string id = name.substr(0, name.size() - std::strlen(kPathSuffix));
    try {
      const auto j = read_path_json(entry.path());
      const auto p = Path::from_json(j);
      PathRecord r;
      r.id = id;
      r.length = p.length();
      const auto meta = j.value("metadata", nlohmann::json::object());
      r.name = meta.value("name", id);
      r.created = meta.value("created", "");
      r.has_demonstration = fs::exists(demo_file(id));
      records_.push_back(r);
    } catch (const std::exception& e) {
      broken_.push_back(escaped(name, 240) + ": " + e.what());
    }
  }
  std::sort(records_.begin(), records_.end(),
            [](const PathRecord& a, const PathRecord& b) { return a.id < b.id; });
  const fs::path active_file = dir_ / "active.json";
  if (fs::exists(active_file)) {
    try {
      const auto j = config::read_json_file(active_file);
      active_.id = j.at("id").get<std::string>();
      // get<uint32_t>() would wrap -1 and make 1.2e20 undefined behaviour; the largest
      // leaves room for the next selection (the version never wraps).
      const auto& version = j.at("version");
      if (!version.is_number_integer() || (version.is_number_unsigned() ? version.get<std::uint64_t>() > kMaxVersion
                                                                        : version.get<std::int64_t>() < 0)) {
        throw PathError("version " + escaped(version.dump(), 64) + " is not an integer in [0, " +
                        std::to_string(kMaxVersion) + "]; the library starts with no active path, version 0");
      }
      active_.version = static_cast<std::uint32_t>(version.get<std::uint64_t>());
      if (!active_.id.empty() && !contains(active_.id)) {
        broken_.push_back("active.json names " + escaped(active_.id) + ", which is not in the library");
        active_.id.clear();
      }
    } catch (const std::exception& e) {
      broken_.push_back(std::string("active.json: ") + e.what());
      active_ = {};
    }
  }
}

fs::path Library::path_file(const std::string& id) const { return dir_ / (id + kPathSuffix); }
fs::path Library::demo_file(const std::string& id) const { return dir_ / (id + kDemoSuffix); }

std::vector<PathRecord> Library::list() const { return records_; }

bool Library::contains(const std::string& id) const {
  return std::any_of(records_.begin(), records_.end(), [&](const PathRecord& r) { return r.id == id; });
}

PathRecord Library::record(const std::string& id) const {
  for (const auto& r : records_) {
    if (r.id == id) return r;
  }
  throw PathError("no path '" + escaped(id) + "' in the library " + escaped(dir_.string(), 240));
}

std::string Library::add(const Path& path, const std::string& name,
                         const std::vector<DemoSample>* demonstration, const nlohmann::json& fit) {
  std::string id = slug(name) + "-" + utc_now("%Y%m%dT%H%M%S");
  for (int k = 2; contains(id) || fs::exists(path_file(id)); ++k) {
    id = slug(name) + "-" + utc_now("%Y%m%dT%H%M%S") + "-" + std::to_string(k);
  }
  auto j = path.to_json();
  const std::string created = utc_now("%Y-%m-%dT%H:%M:%SZ");
  j["metadata"] = {{"id", id}, {"name", name}, {"created", created}, {"length", path.length()},
                   {"demonstration", demonstration ? id + kDemoSuffix : ""},
                   {"demonstration_samples", demonstration ? demonstration->size() : 0}, {"fit", fit}};
  // The demonstration first: a path file never names a demonstration that is missing.
  if (demonstration) write_file_atomically(demo_file(id), demonstration_to_csv(*demonstration));
  write_file_atomically(path_file(id), j.dump(1));
  records_.push_back({id, name, created, path.length(), demonstration != nullptr});
  std::sort(records_.begin(), records_.end(),
            [](const PathRecord& a, const PathRecord& b) { return a.id < b.id; });
  return id;
}

namespace {

// What an imported file's metadata says of it: its name (or `fallback`) and its fit.
ImportedPath imported(const nlohmann::json& j, const std::string& source, const std::string& fallback) {
  ImportedPath out{Path::from_json(j), fallback, nlohmann::json::object()};  // validates
  const auto meta = j.value("metadata", nlohmann::json::object());
  if (!meta.is_object()) throw PathError(escaped(source, 240) + ": metadata must be an object");
  const auto name = meta.find("name");
  if (name != meta.end()) {
    if (!name->is_string()) throw PathError(escaped(source, 240) + ": metadata.name must be a string");
    out.name = name->get<std::string>();
  }
  const auto fit = meta.find("fit");
  if (fit != meta.end() && fit->is_object()) out.fit = *fit;
  out.fit["imported_from"] = source;
  return out;
}

}  // namespace

ImportedPath parse_imported_path(std::string_view text, const std::string& source, const std::string& fallback_name) {
  return imported(parse_path_json(text, source), source, fallback_name);
}

std::string Library::import_file(const fs::path& file) {
  const auto p = imported(read_path_json(file), file.string(), file.stem().string());
  return add(p.path, p.name, nullptr, p.fit);
}

std::string Library::import_text(std::string_view text, const std::string& source) {
  const auto p = parse_imported_path(text, source, "imported path");
  return add(p.path, p.name, nullptr, p.fit);
}

Path Library::load(const std::string& id) const {
  record(id);  // throws if unknown
  return Path::from_json(read_path_json(path_file(id)));
}

void Library::remove(const std::string& id) {
  record(id);
  if (active_.id == id) throw PathError("path '" + escaped(id) + "' is active: select another one first");
  std::error_code ec;
  fs::remove(path_file(id), ec);
  if (ec) throw PathError("cannot delete " + escaped(path_file(id).string(), 240) + ": " + ec.message());
  fs::remove(demo_file(id), ec);
  fsync_dir(dir_);
  records_.erase(std::remove_if(records_.begin(), records_.end(),
                                [&](const PathRecord& r) { return r.id == id; }),
                 records_.end());
}

Library::Active Library::select(const std::string& id) {
  if (!id.empty()) record(id);
  if (active_.version >= kMaxVersion) {
    throw PathError("the active version " + std::to_string(active_.version) + " is the largest (" +
                    std::to_string(kMaxVersion) + "): the active path stays " + escaped(active_.id) +
                    "; delete " + escaped((dir_ / "active.json").string(), 240) + " to count from 0 again");
  }
  Active next{id, active_.version + 1};
  write_file_atomically(dir_ / "active.json",
                        nlohmann::json{{"id", next.id}, {"version", next.version}}.dump() + "\n");
  active_ = next;
  return active_;
}

}  // namespace avf::path
