// segment: tunnel point-cloud segmentation (inner wall vs interfering objects) with a
// tunnel-adapted PointNet++ ([tunnel-pointnet] §2.2, §3) or a geometric baseline. docs/segment.md
#include <nlohmann/json.hpp>

#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/segmentation/allocator.hpp"
#include "tk/segmentation/segment_run.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("segment", [&] {
    tk::core::ToolApp app(
        "segment",
        "Separates the inner wall of a tunnel cloud from interfering objects (rails, ducts, cables,\n"
        "pipes, carts) with a tunnel-adapted PointNet++ ([tunnel-pointnet] §2.2) or a geometric\n"
        "baseline; the output feeds `profiles` through its label field.\n"
        "  segment train a.ply b.ply -o model/ --epochs 100\n"
        "  segment predict scan.ply -o labelled.ply --model model/\n"
        "  segment predict scan.ply -o labelled.ply --method geometric\n"
        "  segment eval labelled.ply --truth scan.ply --report eval.json\n"
        "--threads and the bytes: the geometric method gives the same bytes at any thread count; the\n"
        "network's labels and classes too, but its confidence moves by up to 1e-5 and a training's\n"
        "weights in the last digits (libtorch sums in a thread-dependent order): use --threads 1 where\n"
        "the bytes must repeat.");
    auto& cli = app.cli();
    bool default_malloc = false;
    cli.add_flag("--default-malloc", default_malloc,
                 "Keep glibc's malloc settings (for measurements; by default mmap is off for the large "
                 "activations, see docs/segment.md)");

    std::string device = "auto";
    cli.add_option("--device", device,
                   "Where the network runs: cpu, cuda, or auto (CUDA when this libtorch has it and a GPU "
                   "is visible; Debian's libtorch is CPU-only)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}))
        ->capture_default_str();

    using namespace tk::segmentation;
    // ---- train
    SegmentTrainOptions t;
    std::string out_dir;
    CLI::App* train = cli.add_subcommand("train", "Train a model on labelled tunnel clouds");
    train->add_option("inputs", t.inputs, "Training clouds (PLY, LAS, PCD) with the truth field")->required();
    train->add_option("-o,--output", out_dir, "Model folder (model.json, weights.bin, checkpoint/)")->required();
    train->add_option("--label-field", t.label_field, "Truth field: class (9 tunnel classes) or label (wall/object)")
        ->capture_default_str();
    train->add_option("--classes", t.class_names, "Class names for another field (id order)")->delimiter(',');
    train->add_option("--wall-classes", t.wall_classes, "With --classes: the ids that are inner wall")->delimiter(',');
    auto& n = t.network;
    train->add_option("--points", n.points, "Points per block sample (network input)")->capture_default_str();
    train->add_option("--radii", n.radii, "SA radii [m] (paper 1,2,4,10; classic PointNet++ 0.1,0.2,0.4,0.8)")
        ->delimiter(',')->expected(4)->capture_default_str();
    train->add_option("--neighbours", n.neighbours, "Neighbours per SA ball")->delimiter(',')->expected(4)
        ->capture_default_str();
    train->add_option("--centres", n.centres, "SA centres (default points/4, /16, /64, /256)")->delimiter(',')
        ->expected(4);
    train->add_option("--width", n.width, "Channel multiplier of the classic PointNet++ widths")->capture_default_str();
    train->add_flag("!--no-spatial-attention", n.spatial_attention, "Switch the SA spatial attention off");
    train->add_flag("!--no-gase", n.gase, "Switch the geometry-aware SE before FP off");
    train->add_option("--reduction", n.reduction, "Attention channel reduction r")->capture_default_str();
    train->add_flag("--wall-residual", t.wall_residual,
                    "Also feed each point's residual to the geometric wall fit (r(theta) - rho, in dm) as a "
                    "fourth input channel; the fit's options (below) are kept in the model");
    train->add_option("--residual-slab", t.residual_fit.slab_m, "Wall-residual fit: chainage slab [m]")
        ->capture_default_str();
    train->add_option("--residual-threshold", t.residual_fit.threshold_m,
                      "Wall-residual fit: bins this far inside the curve are dropped from the fit [m]")
        ->capture_default_str();
    auto& tr = t.train;
    train->add_option("--loss", tr.loss.type, "ce, focal, dice or focal+dice")->capture_default_str();
    train->add_option("--focal-alpha", tr.loss.focal_alpha, "Focal loss alpha")->capture_default_str();
    train->add_option("--focal-gamma", tr.loss.focal_gamma, "Focal loss gamma")->capture_default_str();
    train->add_option("--focal-weight", tr.loss.focal_weight, "Weight of the focal term")->capture_default_str();
    train->add_option("--dice-weight", tr.loss.dice_weight, "Weight of the dice term")->capture_default_str();
    train->add_option("--lr", tr.lr, "Adam learning rate")->capture_default_str();
    train->add_option("--weight-decay", tr.weight_decay, "Adam weight decay")->capture_default_str();
    train->add_option("--lr-decay", tr.lr_decay, "Step decay factor")->capture_default_str();
    train->add_option("--lr-step", tr.lr_step_epochs, "Epochs per decay step")->capture_default_str();
    train->add_option("--lr-floor", tr.lr_floor, "Smallest learning rate")->capture_default_str();
    train->add_option("--batch", tr.batch, "Block samples per step")->capture_default_str();
    train->add_option("--epochs", tr.epochs, "Epochs")->capture_default_str();
    train->add_option("--steps-per-epoch", tr.steps_per_epoch, "Steps per epoch (0: blocks / batch)")
        ->capture_default_str();
    train->add_option("--jitter", tr.jitter_m, "Augmentation: input jitter sigma [m]")->capture_default_str();
    train->add_flag("!--no-flip", tr.flip, "Augmentation: no left-right mirroring");
    train->add_option("--block-length", t.blocks.length_m, "Block length along the chainage [m]")->capture_default_str();
    train->add_option("--block-stride", t.blocks.stride_m, "Block stride [m]")->capture_default_str();
    train->add_flag("--resume", t.resume, "Continue from the checkpoint in the model folder");

    // ---- predict
    SegmentPredictOptions p;
    std::string model_dir;
    CLI::App* predict = cli.add_subcommand("predict", "Label every point of a tunnel cloud");
    predict->add_option("input", p.input, "Tunnel cloud (PLY, LAS, PCD)")->required();
    predict->add_option("-o,--output", p.output, "Output cloud: the input plus class, label, confidence")->required();
    predict->add_option("--method", p.method, "network or geometric")->capture_default_str();
    predict->add_option("--model", model_dir, "Model folder (network)");
    predict->add_option("--batch", p.batch, "Block samples per forward pass")->capture_default_str();
    predict->add_option("--votes", p.votes, "Passes over each block")->capture_default_str();
    predict->add_option("--slab", p.geometric.slab_m, "Geometric: chainage slab of a wall fit [m]")->capture_default_str();
    predict->add_option("--threshold", p.geometric.threshold_m, "Geometric: residual inside the wall for an object [m]")
        ->capture_default_str();
    predict->add_option("--harmonics", p.geometric.harmonics, "Geometric: Fourier orders of the wall fit")
        ->capture_default_str();
    predict->add_option("--quantile", p.geometric.quantile, "Geometric: quantile of the radius per angle bin")
        ->capture_default_str();

    // ---- eval
    SegmentEvalOptions e;
    CLI::App* eval = cli.add_subcommand("eval", "OA, IoU, mIoU, precision, recall, F1, confusion (mean +- std over runs)");
    eval->add_option("predictions", e.predictions, "Predicted clouds (one per run)")->required();
    eval->add_option("--truth", e.truths, "Truth cloud(s): one, or one per prediction")->required();
    eval->add_option("--field", e.field, "Compared field: label (wall/object) or class")->capture_default_str();
    eval->add_option("--truth-field", e.truth_field, "Truth field (default: --field)");
    cli.require_subcommand(1);
    if (!app.Parse(argc, argv)) return 0;
    if (!default_malloc && !TuneAllocator()) tk::core::LogWarning("could not tune malloc (mallopt refused)");

    auto& results = app.report().results();
    if (train->parsed()) {
      t.output_dir = out_dir;
      t.device = device;
      t.train.seed = app.common().seed;
      for (const auto& in : t.inputs) app.report().AddInput(in);
      tk::core::StageTimer timer(app.report(), "train");
      RunSegmentTrain(t, app.progress(), &results);
      timer.Stop();
      app.report().AddOutput(out_dir);
    } else if (predict->parsed()) {
      p.model_dir = model_dir;
      p.device = device;
      p.seed = app.common().seed;
      app.report().AddInput(p.input);
      tk::core::StageTimer timer(app.report(), "predict");
      RunSegmentPredict(p, app.progress(), &results);
      timer.Stop();
      app.report().AddOutput(p.output);
    } else {
      for (const auto& in : e.predictions) app.report().AddInput(in);
      RunSegmentEval(e, &results);
      const auto& s = results["summary"];
      const auto pct = [](const nlohmann::json& v) {
        return v.is_number() ? std::to_string(100 * v.get<double>()).substr(0, 6) : std::string("n/a");
      };
      std::string line = "OA " + pct(s["oa"]["mean"]) + " +- " + pct(s["oa"]["std"]) + " %, mIoU " +
                         pct(s["miou"]["mean"]) + " +- " + pct(s["miou"]["std"]) + " %";
      for (const auto& c : s["per_class"]) line += ", IoU " + c["name"].get<std::string>() + " " + pct(c["iou"]["mean"]);
      tk::core::LogInfo(line + " (" + std::to_string(e.predictions.size()) + " runs)");
    }
    app.FinishReport();
    return 0;
  });
}
