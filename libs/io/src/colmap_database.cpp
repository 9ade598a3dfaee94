// The one translation unit that includes sqlite3.h: COLMAP 3.8's database.
#include "tk/io/colmap_database.hpp"

#include <sqlite3.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <system_error>

#include "tk/core/error.hpp"

namespace tk::io {
namespace {

// COLMAP 3.8's CREATE statements, character for character as its database_creator stores them
// in sqlite_master (so `.schema` of our files and COLMAP's are identical).
constexpr const char* kSchema[] = {
    "CREATE TABLE cameras   (camera_id            INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL, "
    "   model                INTEGER                             NOT NULL,    width            "
    "    INTEGER                             NOT NULL,    height               INTEGER        "
    "                     NOT NULL,    params               BLOB,    prior_focal_length   "
    "INTEGER                             NOT NULL)",
    "CREATE TABLE images   (image_id   INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    name      "
    " TEXT                                NOT NULL UNIQUE,    camera_id  INTEGER              "
    "               NOT NULL,    prior_qw   REAL,    prior_qx   REAL,    prior_qy   REAL,    "
    "prior_qz   REAL,    prior_tx   REAL,    prior_ty   REAL,    prior_tz   REAL,CONSTRAINT "
    "image_id_check CHECK(image_id >= 0 and image_id < 2147483647),FOREIGN KEY(camera_id) "
    "REFERENCES cameras(camera_id))",
    "CREATE UNIQUE INDEX index_name ON images(name)",
    "CREATE TABLE keypoints   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER     "
    "          NOT NULL,    cols      INTEGER               NOT NULL,    data      BLOB,FOREIGN "
    "KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE)",
    "CREATE TABLE descriptors   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER   "
    "            NOT NULL,    cols      INTEGER               NOT NULL,    data      "
    "BLOB,FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE)",
    "CREATE TABLE matches   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER         "
    "      NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB)",
    "CREATE TABLE two_view_geometries   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     "
    "INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     "
    "BLOB,    config   INTEGER               NOT NULL,    F        BLOB,    E        BLOB,    H "
    "       BLOB,    qvec     BLOB,    tvec     BLOB)",
};
constexpr int kColmapUserVersion = 3800;  // PRAGMA user_version COLMAP 3.8 sets

struct TableColumns {
  const char* table;
  std::vector<const char*> columns;
};
const TableColumns kRequired[] = {
    {"cameras", {"camera_id", "model", "width", "height", "params", "prior_focal_length"}},
    {"images", {"image_id", "name", "camera_id"}},
    {"keypoints", {"image_id", "rows", "cols", "data"}},
    {"descriptors", {"image_id", "rows", "cols", "data"}},
    {"matches", {"pair_id", "rows", "cols", "data"}},
    {"two_view_geometries",
     {"pair_id", "rows", "cols", "data", "config", "F", "E", "H", "qvec", "tvec"}},
};

class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql, const std::string& file) : db_(db), file_(file) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) {
      const std::string message = sqlite3_errmsg(db);
      sqlite3_finalize(stmt_);
      throw Error(file_ + ": " + message + " (in: " + sql + ")");
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void BindInt64(int i, std::int64_t v) { Check(sqlite3_bind_int64(stmt_, i, v)); }
  void BindDouble(int i, double v) { Check(sqlite3_bind_double(stmt_, i, v)); }
  void BindNull(int i) { Check(sqlite3_bind_null(stmt_, i)); }
  void BindText(int i, const std::string& s) {
    Check(sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT));
  }
  // An empty blob is bound as NULL, as COLMAP does for empty matrices.
  void BindBlob(int i, const void* data, std::size_t bytes) {
    if (bytes == 0) {
      BindNull(i);
      return;
    }
    Check(sqlite3_bind_blob(stmt_, i, data, static_cast<int>(bytes), SQLITE_TRANSIENT));
  }

  // True for a row, false when done.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(file_ + ": " + sqlite3_errmsg(db_));
  }

  std::int64_t Int64(int i) const { return sqlite3_column_int64(stmt_, i); }
  double Double(int i) const { return sqlite3_column_double(stmt_, i); }
  bool IsNull(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
  std::string Text(int i) const {
    const unsigned char* text = sqlite3_column_text(stmt_, i);
    return text ? std::string(reinterpret_cast<const char*>(text),
                              static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i)))
                : std::string();
  }
  std::string Blob(int i) const {
    const void* data = sqlite3_column_blob(stmt_, i);
    const int bytes = sqlite3_column_bytes(stmt_, i);
    return data ? std::string(static_cast<const char*>(data), static_cast<std::size_t>(bytes))
                : std::string();
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) throw Error(file_ + ": " + sqlite3_errmsg(db_));
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string file_;
};

template <typename T>
std::vector<T> BlobAs(const std::string& blob, std::size_t count) {
  std::vector<T> out(count);
  if (count > 0) std::memcpy(out.data(), blob.data(), count * sizeof(T));
  return out;
}

std::string MatchesBlob(const std::vector<ColmapMatch>& matches, bool swap) {
  std::vector<std::uint32_t> data;
  data.reserve(2 * matches.size());
  for (const ColmapMatch& m : matches) {
    data.push_back(swap ? m.point2D_idx2 : m.point2D_idx1);
    data.push_back(swap ? m.point2D_idx1 : m.point2D_idx2);
  }
  return std::string(reinterpret_cast<const char*>(data.data()),
                     data.size() * sizeof(std::uint32_t));
}

std::string Matrix3Blob(const Eigen::Matrix3d& m) {
  // Row-major, as COLMAP stores F, E and H.
  double data[9];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) data[3 * r + c] = m(r, c);
  }
  return std::string(reinterpret_cast<const char*>(data), sizeof(data));
}

}  // namespace

ColmapPairId ColmapPairIdFromImageIds(std::uint32_t image_id1, std::uint32_t image_id2) {
  if (image_id1 >= kColmapMaxNumImages || image_id2 >= kColmapMaxNumImages) {
    throw Error("COLMAP image ids must be below 2147483647, got " + std::to_string(image_id1) +
                " and " + std::to_string(image_id2));
  }
  if (image_id1 == image_id2) {
    throw Error("an image pair needs two different images, got " + std::to_string(image_id1) +
                " twice");
  }
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return kColmapMaxNumImages * image_id1 + image_id2;
}

std::pair<std::uint32_t, std::uint32_t> ColmapImageIdsFromPairId(ColmapPairId pair_id) {
  const auto image_id2 = static_cast<std::uint32_t>(pair_id % kColmapMaxNumImages);
  const auto image_id1 = static_cast<std::uint32_t>((pair_id - image_id2) / kColmapMaxNumImages);
  return {image_id1, image_id2};
}

ColmapKeypoint ColmapKeypoint::FromScaleOrientation(float x, float y, float scale,
                                                    float orientation_rad) {
  ColmapKeypoint k;
  k.x = x;
  k.y = y;
  k.a11 = scale * std::cos(orientation_rad);
  k.a12 = -scale * std::sin(orientation_rad);
  k.a21 = scale * std::sin(orientation_rad);
  k.a22 = scale * std::cos(orientation_rad);
  return k;
}

float ColmapKeypoint::ComputeScale() const {
  return 0.5f * (std::sqrt(a11 * a11 + a21 * a21) + std::sqrt(a12 * a12 + a22 * a22));
}

float ColmapKeypoint::ComputeOrientation() const { return std::atan2(a21, a11); }

ColmapTwoViewGeometry ColmapTwoViewGeometry::Inverted() const {
  ColmapTwoViewGeometry out = *this;
  out.F.transposeInPlace();
  out.E.transposeInPlace();
  // An H that was not estimated (zero) stays zero rather than becoming infinite.
  if (H.determinant() != 0.0) out.H = H.inverse();
  out.cam2_from_cam1 = cam2_from_cam1.Inverse();
  for (ColmapMatch& m : out.inlier_matches) std::swap(m.point2D_idx1, m.point2D_idx2);
  return out;
}

struct ColmapDatabase::Impl {
  std::filesystem::path path;
  std::string name;
  sqlite3* db = nullptr;
  bool in_transaction = false;

  ~Impl() {
    if (db != nullptr) {
      if (in_transaction) sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
      sqlite3_close_v2(db);
    }
  }

  void Exec(const std::string& sql) {
    char* message = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string text = message ? message : sqlite3_errmsg(db);
      sqlite3_free(message);
      throw Error(name + ": " + text);
    }
  }
  Statement Prepare(const std::string& sql) const { return Statement(db, sql, name); }

  bool Exists(const char* table, const char* column, std::int64_t id) const {
    Statement s = Prepare(std::string("SELECT 1 FROM ") + table + " WHERE " + column + " = ?");
    s.BindInt64(1, id);
    return s.Step();
  }

  void CheckSchema() {
    for (const TableColumns& required : kRequired) {
      Statement s = Prepare(std::string("PRAGMA table_info(") + required.table + ")");
      std::vector<std::string> columns;
      while (s.Step()) columns.push_back(s.Text(1));
      if (columns.empty()) {
        throw Error(name + ": not a COLMAP database (no table '" + required.table + "')");
      }
      for (const char* column : required.columns) {
        if (std::find(columns.begin(), columns.end(), column) == columns.end()) {
          throw Error(name + ": not a COLMAP 3.8 database (table '" + required.table +
                      "' has no column '" + column + "')");
        }
      }
    }
  }

  [[noreturn]] void Fail(const std::string& table, std::int64_t id, const std::string& what) const {
    throw Error(name + ": " + table + " " + std::to_string(id) + ": " + what);
  }

  // rows/cols/data with data of rows * cols * element_bytes.
  std::string CheckedBlob(const Statement& s, int first_column, const std::string& table,
                          std::int64_t id, std::size_t element_bytes, std::int64_t* rows,
                          std::int64_t* cols) const {
    *rows = s.Int64(first_column);
    *cols = s.Int64(first_column + 1);
    if (*rows < 0 || *cols < 0) Fail(table, id, "negative rows or cols");
    const std::string blob = s.Blob(first_column + 2);
    const auto expected = static_cast<unsigned long long>(*rows) *
                          static_cast<unsigned long long>(*cols) * element_bytes;
    if (*rows > (std::int64_t{1} << 40) || *cols > (std::int64_t{1} << 20) ||
        blob.size() != expected) {
      Fail(table, id,
           "data holds " + std::to_string(blob.size()) + " bytes, but " + std::to_string(*rows) +
               " x " + std::to_string(*cols) + " x " + std::to_string(element_bytes) +
               " were declared");
    }
    return blob;
  }

  std::vector<ColmapMatch> MatchesFrom(const Statement& s, int first_column,
                                       const std::string& table, std::int64_t pair_id) const {
    std::int64_t rows = 0, cols = 0;
    const std::string blob = CheckedBlob(s, first_column, table, pair_id, 4, &rows, &cols);
    if (rows > 0 && cols != 2) Fail(table, pair_id, "has " + std::to_string(cols) + " columns, not 2");
    const std::vector<std::uint32_t> data =
        BlobAs<std::uint32_t>(blob, static_cast<std::size_t>(rows * cols));
    std::vector<ColmapMatch> matches(static_cast<std::size_t>(rows));
    for (std::size_t i = 0; i < matches.size(); ++i) {
      matches[i] = {data[2 * i], data[2 * i + 1]};
    }
    return matches;
  }

  ColmapTwoViewGeometry GeometryFrom(const Statement& s, int first_column,
                                     std::int64_t pair_id) const {
    const std::string table = "two_view_geometries pair";
    ColmapTwoViewGeometry g;
    g.inlier_matches = MatchesFrom(s, first_column, table, pair_id);
    const std::int64_t config = s.Int64(first_column + 3);
    if (config < 0 || config > 8) Fail(table, pair_id, "unknown config " + std::to_string(config));
    g.config = static_cast<ColmapTwoViewConfig>(config);
    auto doubles = [&](int column, std::size_t n, const char* what) {
      const std::string blob = s.Blob(column);
      if (blob.empty()) return std::vector<double>();
      if (blob.size() != n * sizeof(double)) {
        Fail(table, pair_id, std::string(what) + " holds " + std::to_string(blob.size()) +
                                 " bytes, not " + std::to_string(n * sizeof(double)));
      }
      return BlobAs<double>(blob, n);
    };
    const char* names[] = {"F", "E", "H"};
    Eigen::Matrix3d* matrices[] = {&g.F, &g.E, &g.H};
    for (int k = 0; k < 3; ++k) {
      const std::vector<double> m = doubles(first_column + 4 + k, 9, names[k]);
      if (m.empty()) continue;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) (*matrices[k])(r, c) = m[static_cast<std::size_t>(3 * r + c)];
      }
    }
    const std::vector<double> q = doubles(first_column + 7, 4, "qvec");
    if (!q.empty()) {
      g.cam2_from_cam1.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    }
    const std::vector<double> t = doubles(first_column + 8, 3, "tvec");
    if (!t.empty()) g.cam2_from_cam1.translation = Eigen::Vector3d(t[0], t[1], t[2]);
    return g;
  }

  ColmapDatabaseImage ImageFrom(const Statement& s) const {
    ColmapDatabaseImage image;
    image.image_id = static_cast<std::uint32_t>(s.Int64(0));
    image.name = s.Text(1);
    image.camera_id = static_cast<std::uint32_t>(s.Int64(2));
    bool has_q = true, has_t = true;
    for (int i = 3; i < 7; ++i) has_q = has_q && !s.IsNull(i);
    for (int i = 7; i < 10; ++i) has_t = has_t && !s.IsNull(i);
    if (has_q) image.prior_qvec = Eigen::Vector4d(s.Double(3), s.Double(4), s.Double(5), s.Double(6));
    if (has_t) image.prior_tvec = Eigen::Vector3d(s.Double(7), s.Double(8), s.Double(9));
    return image;
  }
};

ColmapDatabase::ColmapDatabase(const std::filesystem::path& path, ColmapDatabaseMode mode)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->name = path.string();
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (mode == ColmapDatabaseMode::kCreate && exists) {
    throw Error(impl_->name + ": already exists (refusing to overwrite a database)");
  }
  if (mode != ColmapDatabaseMode::kCreate) {
    if (!exists) throw Error(impl_->name + ": no such file");
    if (std::filesystem::is_directory(path, ec)) throw Error(impl_->name + ": is a directory");
  }
  const int flags = mode == ColmapDatabaseMode::kReadOnly ? SQLITE_OPEN_READONLY
                    : mode == ColmapDatabaseMode::kReadWrite
                        ? SQLITE_OPEN_READWRITE
                        : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(impl_->name.c_str(), &impl_->db, flags, nullptr) != SQLITE_OK) {
    const std::string message = impl_->db ? sqlite3_errmsg(impl_->db) : "out of memory";
    throw Error(impl_->name + ": cannot open database: " + message);
  }
  sqlite3_extended_result_codes(impl_->db, 0);
  try {
    impl_->Exec("PRAGMA foreign_keys=ON");
    if (mode == ColmapDatabaseMode::kCreate) {
      impl_->Exec("BEGIN");
      for (const char* sql : kSchema) impl_->Exec(sql);
      impl_->Exec("PRAGMA user_version=" + std::to_string(kColmapUserVersion));
      impl_->Exec("COMMIT");
    } else {
      // The first read tells an SQLite file from anything else.
      Statement probe = impl_->Prepare("SELECT count(*) FROM sqlite_master");
      probe.Step();
    }
    impl_->CheckSchema();
  } catch (const Error& e) {
    const std::string message = e.what();
    if (mode == ColmapDatabaseMode::kCreate) {
      impl_.reset();
      std::filesystem::remove(path, ec);
    }
    if (message.find("file is not a database") != std::string::npos) {
      throw Error(path.string() + ": not an SQLite database");
    }
    throw;
  }
}

ColmapDatabase::~ColmapDatabase() = default;
ColmapDatabase::ColmapDatabase(ColmapDatabase&&) noexcept = default;
ColmapDatabase& ColmapDatabase::operator=(ColmapDatabase&&) noexcept = default;

const std::filesystem::path& ColmapDatabase::path() const { return impl_->path; }

void ColmapDatabase::BeginTransaction() {
  if (impl_->in_transaction) throw Error(impl_->name + ": a transaction is already open");
  impl_->Exec("BEGIN");
  impl_->in_transaction = true;
}

void ColmapDatabase::Commit() {
  if (!impl_->in_transaction) throw Error(impl_->name + ": no transaction to commit");
  impl_->Exec("COMMIT");
  impl_->in_transaction = false;
}

std::uint32_t ColmapDatabase::AddCamera(const geometry::Camera& camera, bool prior_focal_length,
                                        std::optional<std::uint32_t> camera_id) {
  camera.Validate(impl_->name + ": camera");
  if (camera_id && impl_->Exists("cameras", "camera_id", *camera_id)) {
    throw Error(impl_->name + ": camera id " + std::to_string(*camera_id) + " is taken");
  }
  Statement s = impl_->Prepare(
      "INSERT INTO cameras(camera_id, model, width, height, params, prior_focal_length) "
      "VALUES(?, ?, ?, ?, ?, ?)");
  if (camera_id) {
    s.BindInt64(1, *camera_id);
  } else {
    s.BindNull(1);
  }
  s.BindInt64(2, geometry::CameraModelId(camera.model));
  s.BindInt64(3, camera.width);
  s.BindInt64(4, camera.height);
  s.BindBlob(5, camera.params.data(), camera.params.size() * sizeof(double));
  s.BindInt64(6, prior_focal_length ? 1 : 0);
  s.Step();
  return static_cast<std::uint32_t>(sqlite3_last_insert_rowid(impl_->db));
}

std::uint32_t ColmapDatabase::AddImage(const ColmapDatabaseImage& image, bool use_image_id) {
  if (image.name.empty()) throw Error(impl_->name + ": an image needs a name");
  if (!impl_->Exists("cameras", "camera_id", image.camera_id)) {
    throw Error(impl_->name + ": image '" + image.name + "' refers to camera " +
                std::to_string(image.camera_id) + ", which is not in the database");
  }
  if (FindImage(image.name)) {
    throw Error(impl_->name + ": an image named '" + image.name + "' exists already");
  }
  if (use_image_id) {
    if (image.image_id >= kColmapMaxNumImages) {
      throw Error(impl_->name + ": image id " + std::to_string(image.image_id) +
                  " is not below 2147483647");
    }
    if (impl_->Exists("images", "image_id", image.image_id)) {
      throw Error(impl_->name + ": image id " + std::to_string(image.image_id) + " is taken");
    }
  }
  Statement s = impl_->Prepare(
      "INSERT INTO images(image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, "
      "prior_tx, prior_ty, prior_tz) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  if (use_image_id) {
    s.BindInt64(1, image.image_id);
  } else {
    s.BindNull(1);
  }
  s.BindText(2, image.name);
  s.BindInt64(3, image.camera_id);
  for (int i = 0; i < 4; ++i) {
    if (image.prior_qvec) {
      s.BindDouble(4 + i, (*image.prior_qvec)(i));
    } else {
      s.BindNull(4 + i);
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (image.prior_tvec) {
      s.BindDouble(8 + i, (*image.prior_tvec)(i));
    } else {
      s.BindNull(8 + i);
    }
  }
  s.Step();
  return static_cast<std::uint32_t>(sqlite3_last_insert_rowid(impl_->db));
}

void ColmapDatabase::WriteKeypoints(std::uint32_t image_id,
                                    const std::vector<ColmapKeypoint>& keypoints) {
  if (!impl_->Exists("images", "image_id", image_id)) {
    impl_->Fail("keypoints of image", image_id, "no such image");
  }
  std::vector<float> data;
  data.reserve(6 * keypoints.size());
  for (const ColmapKeypoint& k : keypoints) {
    for (const float v : {k.x, k.y, k.a11, k.a12, k.a21, k.a22}) {
      if (!std::isfinite(v)) impl_->Fail("keypoints of image", image_id, "NaN or infinite value");
      data.push_back(v);
    }
  }
  Statement s = impl_->Prepare(
      "INSERT OR REPLACE INTO keypoints(image_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  s.BindInt64(1, image_id);
  s.BindInt64(2, static_cast<std::int64_t>(keypoints.size()));
  s.BindInt64(3, 6);
  s.BindBlob(4, data.data(), data.size() * sizeof(float));
  s.Step();
}

void ColmapDatabase::WriteDescriptors(std::uint32_t image_id,
                                      const ColmapDescriptors& descriptors) {
  if (!impl_->Exists("images", "image_id", image_id)) {
    impl_->Fail("descriptors of image", image_id, "no such image");
  }
  Statement s = impl_->Prepare(
      "INSERT OR REPLACE INTO descriptors(image_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  s.BindInt64(1, image_id);
  s.BindInt64(2, descriptors.rows());
  s.BindInt64(3, descriptors.rows() > 0 ? descriptors.cols() : 128);
  s.BindBlob(4, descriptors.data(), static_cast<std::size_t>(descriptors.size()));
  s.Step();
}

void ColmapDatabase::WriteMatches(std::uint32_t image_id1, std::uint32_t image_id2,
                                  const std::vector<ColmapMatch>& matches) {
  const ColmapPairId pair_id = ColmapPairIdFromImageIds(image_id1, image_id2);
  const std::string blob = MatchesBlob(matches, image_id1 > image_id2);
  Statement s = impl_->Prepare(
      "INSERT OR REPLACE INTO matches(pair_id, rows, cols, data) VALUES(?, ?, ?, ?)");
  s.BindInt64(1, static_cast<std::int64_t>(pair_id));
  s.BindInt64(2, static_cast<std::int64_t>(matches.size()));
  s.BindInt64(3, 2);
  s.BindBlob(4, blob.data(), blob.size());
  s.Step();
}

void ColmapDatabase::WriteTwoViewGeometry(std::uint32_t image_id1, std::uint32_t image_id2,
                                          const ColmapTwoViewGeometry& geometry) {
  const ColmapPairId pair_id = ColmapPairIdFromImageIds(image_id1, image_id2);
  const ColmapTwoViewGeometry g = image_id1 > image_id2 ? geometry.Inverted() : geometry;
  const std::string inliers = MatchesBlob(g.inlier_matches, false);
  Statement s = impl_->Prepare(
      "INSERT OR REPLACE INTO two_view_geometries(pair_id, rows, cols, data, config, F, E, H, "
      "qvec, tvec) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.BindInt64(1, static_cast<std::int64_t>(pair_id));
  s.BindInt64(2, static_cast<std::int64_t>(g.inlier_matches.size()));
  s.BindInt64(3, 2);
  s.BindBlob(4, inliers.data(), inliers.size());
  s.BindInt64(5, static_cast<int>(g.config));
  if (g.inlier_matches.empty()) {
    for (int i = 6; i <= 10; ++i) s.BindNull(i);  // what COLMAP writes without inliers
  } else {
    const std::string f = Matrix3Blob(g.F), e = Matrix3Blob(g.E), h = Matrix3Blob(g.H);
    const double q[4] = {g.cam2_from_cam1.rotation.w(), g.cam2_from_cam1.rotation.x(),
                         g.cam2_from_cam1.rotation.y(), g.cam2_from_cam1.rotation.z()};
    const double t[3] = {g.cam2_from_cam1.translation.x(), g.cam2_from_cam1.translation.y(),
                         g.cam2_from_cam1.translation.z()};
    s.BindBlob(6, f.data(), f.size());
    s.BindBlob(7, e.data(), e.size());
    s.BindBlob(8, h.data(), h.size());
    s.BindBlob(9, q, sizeof(q));
    s.BindBlob(10, t, sizeof(t));
  }
  s.Step();
}

std::vector<ColmapDatabaseCamera> ColmapDatabase::ReadCameras() const {
  Statement s = impl_->Prepare(
      "SELECT camera_id, model, width, height, params, prior_focal_length FROM cameras "
      "ORDER BY camera_id");
  std::vector<ColmapDatabaseCamera> cameras;
  while (s.Step()) {
    ColmapDatabaseCamera c;
    c.camera_id = static_cast<std::uint32_t>(s.Int64(0));
    const std::int64_t model_id = s.Int64(1);
    try {
      c.camera.model = geometry::CameraModelFromId(static_cast<int>(model_id));
    } catch (const Error& e) {
      impl_->Fail("camera", c.camera_id, e.what());
    }
    const std::int64_t width = s.Int64(2), height = s.Int64(3);
    if (width <= 0 || height <= 0 || width > 2147483647 || height > 2147483647) {
      impl_->Fail("camera", c.camera_id, "size out of range");
    }
    c.camera.width = static_cast<int>(width);
    c.camera.height = static_cast<int>(height);
    const std::string params = s.Blob(4);
    const std::size_t expected = geometry::NumParams(c.camera.model);
    if (params.size() != expected * sizeof(double)) {
      impl_->Fail("camera", c.camera_id,
                  "params hold " + std::to_string(params.size()) + " bytes, " +
                      geometry::CameraModelName(c.camera.model) + " needs " +
                      std::to_string(expected * sizeof(double)));
    }
    c.camera.params = BlobAs<double>(params, expected);
    c.prior_focal_length = s.Int64(5) != 0;
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<ColmapDatabaseImage> ColmapDatabase::ReadImages() const {
  Statement s = impl_->Prepare(
      "SELECT image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, "
      "prior_ty, prior_tz FROM images ORDER BY image_id");
  std::vector<ColmapDatabaseImage> images;
  while (s.Step()) images.push_back(impl_->ImageFrom(s));
  return images;
}

std::optional<ColmapDatabaseImage> ColmapDatabase::FindImage(const std::string& name) const {
  Statement s = impl_->Prepare(
      "SELECT image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, "
      "prior_ty, prior_tz FROM images WHERE name = ?");
  s.BindText(1, name);
  if (!s.Step()) return std::nullopt;
  return impl_->ImageFrom(s);
}

std::vector<ColmapKeypoint> ColmapDatabase::ReadKeypoints(std::uint32_t image_id) const {
  Statement s = impl_->Prepare("SELECT rows, cols, data FROM keypoints WHERE image_id = ?");
  s.BindInt64(1, image_id);
  if (!s.Step()) return {};
  std::int64_t rows = 0, cols = 0;
  const std::string blob =
      impl_->CheckedBlob(s, 0, "keypoints of image", image_id, sizeof(float), &rows, &cols);
  if (rows > 0 && cols != 2 && cols != 4 && cols != 6) {
    impl_->Fail("keypoints of image", image_id,
                "has " + std::to_string(cols) + " columns (COLMAP reads 2, 4 or 6)");
  }
  const std::vector<float> data = BlobAs<float>(blob, static_cast<std::size_t>(rows * cols));
  std::vector<ColmapKeypoint> keypoints(static_cast<std::size_t>(rows));
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const float* row = data.data() + i * static_cast<std::size_t>(cols);
    for (std::int64_t c = 0; c < cols; ++c) {
      if (!std::isfinite(row[c])) {
        impl_->Fail("keypoints of image", image_id, "NaN or infinite value in row " + std::to_string(i));
      }
    }
    if (cols == 2) {
      keypoints[i].x = row[0];
      keypoints[i].y = row[1];
    } else if (cols == 4) {
      keypoints[i] = ColmapKeypoint::FromScaleOrientation(row[0], row[1], row[2], row[3]);
    } else {
      keypoints[i] = {row[0], row[1], row[2], row[3], row[4], row[5]};
    }
  }
  return keypoints;
}

ColmapDescriptors ColmapDatabase::ReadDescriptors(std::uint32_t image_id) const {
  Statement s = impl_->Prepare("SELECT rows, cols, data FROM descriptors WHERE image_id = ?");
  s.BindInt64(1, image_id);
  if (!s.Step()) return ColmapDescriptors(0, 128);
  std::int64_t rows = 0, cols = 0;
  const std::string blob =
      impl_->CheckedBlob(s, 0, "descriptors of image", image_id, 1, &rows, &cols);
  ColmapDescriptors descriptors(rows, cols);
  if (!blob.empty()) std::memcpy(descriptors.data(), blob.data(), blob.size());
  return descriptors;
}

std::vector<ColmapMatch> ColmapDatabase::ReadMatches(std::uint32_t image_id1,
                                                     std::uint32_t image_id2) const {
  const ColmapPairId pair_id = ColmapPairIdFromImageIds(image_id1, image_id2);
  Statement s = impl_->Prepare("SELECT rows, cols, data FROM matches WHERE pair_id = ?");
  s.BindInt64(1, static_cast<std::int64_t>(pair_id));
  if (!s.Step()) return {};
  std::vector<ColmapMatch> matches =
      impl_->MatchesFrom(s, 0, "matches pair", static_cast<std::int64_t>(pair_id));
  if (image_id1 > image_id2) {
    for (ColmapMatch& m : matches) std::swap(m.point2D_idx1, m.point2D_idx2);
  }
  return matches;
}

std::optional<ColmapTwoViewGeometry> ColmapDatabase::ReadTwoViewGeometry(
    std::uint32_t image_id1, std::uint32_t image_id2) const {
  const ColmapPairId pair_id = ColmapPairIdFromImageIds(image_id1, image_id2);
  Statement s = impl_->Prepare(
      "SELECT rows, cols, data, config, F, E, H, qvec, tvec FROM two_view_geometries WHERE "
      "pair_id = ?");
  s.BindInt64(1, static_cast<std::int64_t>(pair_id));
  if (!s.Step()) return std::nullopt;
  const ColmapTwoViewGeometry g = impl_->GeometryFrom(s, 0, static_cast<std::int64_t>(pair_id));
  return image_id1 > image_id2 ? g.Inverted() : g;
}

std::vector<std::pair<ColmapPairId, std::vector<ColmapMatch>>> ColmapDatabase::ReadAllMatches()
    const {
  Statement s = impl_->Prepare("SELECT pair_id, rows, cols, data FROM matches ORDER BY pair_id");
  std::vector<std::pair<ColmapPairId, std::vector<ColmapMatch>>> all;
  while (s.Step()) {
    const std::int64_t pair_id = s.Int64(0);
    all.emplace_back(static_cast<ColmapPairId>(pair_id),
                     impl_->MatchesFrom(s, 1, "matches pair", pair_id));
  }
  return all;
}

std::vector<std::pair<ColmapPairId, ColmapTwoViewGeometry>>
ColmapDatabase::ReadAllTwoViewGeometries() const {
  Statement s = impl_->Prepare(
      "SELECT pair_id, rows, cols, data, config, F, E, H, qvec, tvec FROM two_view_geometries "
      "ORDER BY pair_id");
  std::vector<std::pair<ColmapPairId, ColmapTwoViewGeometry>> all;
  while (s.Step()) {
    const std::int64_t pair_id = s.Int64(0);
    all.emplace_back(static_cast<ColmapPairId>(pair_id), impl_->GeometryFrom(s, 1, pair_id));
  }
  return all;
}

std::size_t ColmapDatabase::NumCameras() const {
  Statement s = impl_->Prepare("SELECT count(*) FROM cameras");
  s.Step();
  return static_cast<std::size_t>(s.Int64(0));
}

std::size_t ColmapDatabase::NumImages() const {
  Statement s = impl_->Prepare("SELECT count(*) FROM images");
  s.Step();
  return static_cast<std::size_t>(s.Int64(0));
}

}  // namespace tk::io
