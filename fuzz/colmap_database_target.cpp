// The COLMAP database as `match` writes it and `sfm` reads it, with rows of any content: SQLite
// itself is fuzzed elsewhere, so the bytes describe rows (one a line) that go into a database of
// COLMAP's schema through SQL, unchecked, and the readers get whatever they hold. A line is
//   c id,model,width,height,PARAMS,prior     cameras (PARAMS: doubles, ';' between them)
//   i id,name,camera_id                      images
//   k id,rows,cols,HEX                       keypoints (HEX: the blob's bytes)
//   d id,rows,cols,HEX                       descriptors
//   m pair_id,rows,cols,HEX                  matches
//   t pair_id,rows,cols,HEX,config,HEX,HEX,HEX,HEX,HEX   two_view_geometries (data, F, E, H, qvec, tvec)
// Fields that do not parse become 0 or an empty blob.
#include "colmap_database_target.hpp"

#include <sqlite3.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/io/colmap_database.hpp"

namespace tk::fuzz {
namespace {

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(text);
  while (std::getline(in, field, sep)) out.push_back(field);
  return out;
}

long long Integer(const std::vector<std::string>& f, std::size_t i) {
  return i < f.size() ? std::strtoll(f[i].c_str(), nullptr, 10) : 0;
}

std::string Hex(const std::vector<std::string>& f, std::size_t i) {
  std::string out;
  if (i >= f.size()) return out;
  const std::string& h = f[i];
  for (std::size_t k = 0; k + 1 < h.size(); k += 2) {
    out.push_back(static_cast<char>(std::strtol(h.substr(k, 2).c_str(), nullptr, 16)));
  }
  return out;
}

std::string Doubles(const std::vector<std::string>& f, std::size_t i) {
  std::string out;
  if (i >= f.size()) return out;
  for (const std::string& v : Split(f[i], ';')) {
    const double d = std::strtod(v.c_str(), nullptr);
    out.append(reinterpret_cast<const char*>(&d), sizeof d);
  }
  return out;
}

// One INSERT with its values bound in order: integers, text or blobs.
struct Value {
  enum { kInteger, kText, kBlob } kind;
  long long integer = 0;
  std::string bytes;
};

void Insert(sqlite3* db, const std::string& sql, const std::vector<Value>& values) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) return;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const int at = static_cast<int>(k) + 1;
    const Value& v = values[k];
    if (v.kind == Value::kInteger) {
      sqlite3_bind_int64(stmt, at, v.integer);
    } else if (v.kind == Value::kText) {
      sqlite3_bind_text(stmt, at, v.bytes.data(), static_cast<int>(v.bytes.size()), SQLITE_TRANSIENT);
    } else if (v.bytes.empty()) {
      sqlite3_bind_null(stmt, at);
    } else {
      sqlite3_bind_blob(stmt, at, v.bytes.data(), static_cast<int>(v.bytes.size()), SQLITE_TRANSIENT);
    }
  }
  sqlite3_step(stmt);  // a constraint violation just leaves the row out
  sqlite3_finalize(stmt);
}

Value I(long long v) { return {Value::kInteger, v, {}}; }
Value T(std::string s) { return {Value::kText, 0, std::move(s)}; }
Value B(std::string s) { return {Value::kBlob, 0, std::move(s)}; }

void InsertRows(const std::filesystem::path& path, const std::string& text) {
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) {
    sqlite3_close(db);
    return;
  }
  // A scratch file: no journal, no sync (the rows, not the durability, are under test).
  sqlite3_exec(db, "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF; BEGIN", nullptr, nullptr, nullptr);
  for (const std::string& line : Split(text, '\n')) {
    if (line.size() < 2) continue;
    const std::vector<std::string> f = Split(line.substr(2), ',');
    switch (line[0]) {
      case 'c':
        Insert(db, "INSERT INTO cameras VALUES (?, ?, ?, ?, ?, ?)",
               {I(Integer(f, 0)), I(Integer(f, 1)), I(Integer(f, 2)), I(Integer(f, 3)), B(Doubles(f, 4)),
                I(Integer(f, 5))});
        break;
      case 'i':
        Insert(db, "INSERT INTO images (image_id, name, camera_id) VALUES (?, ?, ?)",
               {I(Integer(f, 0)), T(f.size() > 1 ? f[1] : ""), I(Integer(f, 2))});
        break;
      case 'k':
      case 'd':
      case 'm':
        Insert(db,
               std::string("INSERT INTO ") +
                   (line[0] == 'k' ? "keypoints" : line[0] == 'd' ? "descriptors" : "matches") +
                   " VALUES (?, ?, ?, ?)",
               {I(Integer(f, 0)), I(Integer(f, 1)), I(Integer(f, 2)), B(Hex(f, 3))});
        break;
      case 't':
        Insert(db, "INSERT INTO two_view_geometries VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
               {I(Integer(f, 0)), I(Integer(f, 1)), I(Integer(f, 2)), B(Hex(f, 3)), I(Integer(f, 4)), B(Hex(f, 5)),
                B(Hex(f, 6)), B(Hex(f, 7)), B(Hex(f, 8)), B(Hex(f, 9))});
        break;
      default:
        break;
    }
  }
  sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  sqlite3_close(db);
}

}  // namespace

void RunColmapDatabaseTarget(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  // The empty schema is made once and copied: creating it is most of the time of a small input.
  static const std::filesystem::path empty = [&] {
    const std::filesystem::path p = path.parent_path() / "empty-schema.db";
    std::filesystem::remove(p);
    { io::ColmapDatabase create(p, io::ColmapDatabaseMode::kCreate); }
    return p;
  }();
  std::filesystem::copy_file(empty, path, std::filesystem::copy_options::overwrite_existing);
  InsertRows(path, std::string(reinterpret_cast<const char*>(data), size));
  const io::ColmapDatabase db(path, io::ColmapDatabaseMode::kReadOnly);
  // Every reader, each on its own: a refusal (tk::Error) of one table leaves the others to test.
  const auto each = [](const auto& read) {
    try {
      read();
    } catch (const tk::Error&) {
    }
  };
  each([&] { db.ReadCameras(); });
  each([&] {
    for (const io::ColmapDatabaseImage& image : db.ReadImages()) {
      each([&] { db.ReadKeypoints(image.image_id); });
      each([&] { db.ReadDescriptors(image.image_id); });
      each([&] { db.FindImage(image.name); });
    }
  });
  each([&] { db.ReadAllMatches(); });
  each([&] { db.ReadAllTwoViewGeometries(); });
}

}  // namespace tk::fuzz
