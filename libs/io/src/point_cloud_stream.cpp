#include "tk/io/point_cloud_stream.hpp"

#include "stream_sink.hpp"
#include "tk/core/error.hpp"

namespace tk::io {
namespace {

// The schema without points, kept to check each chunk against.
struct Schema {
  Eigen::Vector3d origin;
  bool normals = false;
  bool colors = false;
  std::vector<std::pair<std::string, ScalarType>> fields;
};

}  // namespace

namespace detail {
class CheckedSink : public PointCloudStreamWriter::Sink {
 public:
  CheckedSink(std::unique_ptr<PointCloudStreamWriter::Sink> inner, const PointCloud& schema,
              std::string source)
      : inner_(std::move(inner)), source_(std::move(source)) {
    schema_.origin = schema.origin;
    schema_.normals = schema.has_normals();
    schema_.colors = schema.has_colors();
    for (const auto& f : schema.fields) schema_.fields.emplace_back(f.name, f.type);
  }

  void Append(const PointCloud& chunk) override {
    if (closed_) throw Error(source_ + ": Append after Close");
    if (chunk.empty()) return;
    chunk.Validate(source_);
    if (chunk.origin != schema_.origin) {
      throw Error(source_ + ": a chunk's origin differs from the stream's origin");
    }
    if (chunk.has_normals() != schema_.normals || chunk.has_colors() != schema_.colors) {
      throw Error(source_ + ": a chunk's normals/colours differ from the stream's schema");
    }
    bool same = chunk.fields.size() == schema_.fields.size();
    for (std::size_t i = 0; same && i < chunk.fields.size(); ++i) {
      same = chunk.fields[i].name == schema_.fields[i].first &&
             chunk.fields[i].type == schema_.fields[i].second;
    }
    if (!same) throw Error(source_ + ": a chunk's fields differ from the stream's schema");
    inner_->count = count;
    inner_->Append(chunk);
    count += chunk.size();
    inner_->count = count;
  }

  void Close() override {
    if (closed_) return;
    inner_->count = count;
    inner_->Close();
    closed_ = true;
  }

 private:
  std::unique_ptr<PointCloudStreamWriter::Sink> inner_;
  std::string source_;
  Schema schema_;
  bool closed_ = false;
};
}  // namespace detail

PointCloudStreamWriter::PointCloudStreamWriter(const std::filesystem::path& path,
                                               const PointCloud& schema,
                                               const PointCloudWriteOptions& options) {
  if (!schema.empty()) {
    throw Error(path.string() + ": the stream schema must have no points (got " +
                std::to_string(schema.size()) + ")");
  }
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  if (!schema.origin.allFinite()) throw Error(path.string() + ": the origin is not finite");
  std::unique_ptr<Sink> inner;
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      inner = detail::MakePlyStreamSink(path, schema, options.ply);
      break;
  }
  if (!inner) {
    throw Error(path.string() + ": streaming output is not supported for this format");
  }
  sink_ = std::make_unique<detail::CheckedSink>(std::move(inner), schema, path.string());
}

PointCloudStreamWriter::~PointCloudStreamWriter() = default;

void PointCloudStreamWriter::Append(const PointCloud& chunk) { sink_->Append(chunk); }
void PointCloudStreamWriter::Close() { sink_->Close(); }
std::uint64_t PointCloudStreamWriter::count() const { return sink_->count; }

}  // namespace tk::io
