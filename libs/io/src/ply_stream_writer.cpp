// PLY output for PointCloudStreamWriter: the header reserves room for any vertex count (a blank
// comment line pads it to a fixed size) and is rewritten with the real count on Close().
#include <limits>
#include <string>

#include "ply_layout.hpp"
#include "stream_sink.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::io::detail {
namespace {

class PlyStreamSink : public PointCloudStreamWriter::Sink {
 public:
  PlyStreamSink(const std::filesystem::path& path, const PointCloudSchema& schema,
                const PlyWriteOptions& options)
      : file_(path), options_(options), source_(path.string()) {
    std::string why;
    if (!options.Check(&why)) throw UsageError("PLY write options: " + why);
    const double origin_abs = schema.origin.cwiseAbs().maxCoeff();
    layout_ =
        MakePlyVertexLayout(schema, ChooseCoordinateType(schema, options.coordinates, origin_abs));
    // Room for the longest count: the header written now with 0 and on Close with the real
    // count have the same length.
    const std::size_t digits = std::to_string(std::numeric_limits<std::uint64_t>::max()).size();
    header_bytes_ = PlyHeaderText(options_, layout_, 0, nullptr).size() +
                    std::string("comment\n").size() + digits;
    WriteHeader();
  }

  void Append(const PointCloud& chunk) override {
    WritePlyVertices(file_.stream(), chunk, layout_, options_.encoding, source_);
  }

  void Close() override {
    file_.stream().seekp(0);
    WriteHeader();
    file_.Commit();
  }

 private:
  void WriteHeader() {
    const std::string h = PlyHeaderText(options_, layout_, count, nullptr, header_bytes_);
    file_.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
  }

  tk::core::AtomicFile file_;
  PlyWriteOptions options_;
  std::string source_;
  PlyVertexLayout layout_;
  std::size_t header_bytes_ = 0;
};

}  // namespace

std::unique_ptr<PointCloudStreamWriter::Sink> MakePlyStreamSink(const std::filesystem::path& path,
                                                                const PointCloudSchema& schema,
                                                                const PlyWriteOptions& options) {
  return std::make_unique<PlyStreamSink>(path, schema, options);
}

}  // namespace tk::io::detail
