#include "tk/io/point_cloud_stream.hpp"

#include "stream_sink.hpp"
#include "tk/core/error.hpp"

namespace tk::io {
PointCloudSchema PointCloudSchema::Like(const PointCloud& cloud) {
  PointCloudSchema schema;
  schema.origin = cloud.origin;
  schema.coordinate_type = cloud.coordinate_type;
  schema.normals = cloud.has_normals();
  schema.colors = cloud.has_colors();
  for (const auto& f : cloud.fields) schema.fields.push_back(Field{f.name, f.type});
  return schema;
}

bool PointCloudSchema::Matches(const PointCloud& cloud, std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (cloud.origin != origin) return fail("its origin differs from the stream's origin");
  if (cloud.has_normals() != normals)
    return fail("it has normals where the stream has none, or the other way round");
  if (cloud.has_colors() != colors)
    return fail("it has colours where the stream has none, or the other way round");
  if (cloud.fields.size() != fields.size())
    return fail("its fields differ from the stream's fields");
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (cloud.fields[i].name != fields[i].name || cloud.fields[i].type != fields[i].type) {
      return fail("its field '" + cloud.fields[i].name + "' differs from the stream's field '" +
                  fields[i].name + "' (name or type)");
    }
  }
  return true;
}

namespace detail {
class CheckedSink : public PointCloudStreamWriter::Sink {
 public:
  CheckedSink(std::unique_ptr<PointCloudStreamWriter::Sink> inner, PointCloudSchema schema,
              std::string source)
      : inner_(std::move(inner)), source_(std::move(source)), schema_(std::move(schema)) {
    notes = inner_->notes;
  }

  void Append(const PointCloud& chunk) override {
    if (closed_) throw Error(source_ + ": Append after Close");
    if (chunk.empty()) return;
    chunk.Validate(source_);
    std::string why;
    if (!schema_.Matches(chunk, &why)) throw Error(source_ + ": a chunk does not fit: " + why);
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
  PointCloudSchema schema_;
  bool closed_ = false;
};
}  // namespace detail

PointCloudStreamWriter::PointCloudStreamWriter(const std::filesystem::path& path,
                                               const PointCloudSchema& schema,
                                               const PointCloudWriteOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  if (!schema.origin.allFinite()) throw Error(path.string() + ": the origin is not finite");
  std::unique_ptr<Sink> inner;
  switch (CloudFormatFromPath(path)) {
    case CloudFormat::kPly:
      inner = detail::MakePlyStreamSink(path, schema, options.ply);
      break;
    case CloudFormat::kLas:
      inner = detail::MakeLasStreamSink(path, schema, options.las);
      break;
    case CloudFormat::kPcd:
    case CloudFormat::kXyz:
      break;
  }
  if (!inner) {
    throw Error(path.string() + ": streaming output is written as .ply or .las only");
  }
  sink_ = std::make_unique<detail::CheckedSink>(std::move(inner), schema, path.string());
}

PointCloudStreamWriter::~PointCloudStreamWriter() = default;

void PointCloudStreamWriter::Append(const PointCloud& chunk) { sink_->Append(chunk); }
void PointCloudStreamWriter::Close() { sink_->Close(); }
std::uint64_t PointCloudStreamWriter::count() const { return sink_->count; }
const std::vector<std::string>& PointCloudStreamWriter::notes() const { return sink_->notes; }

}  // namespace tk::io
