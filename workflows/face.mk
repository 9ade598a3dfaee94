# The photo workflow of a tunnel face, as Make rules on real files:
#   photos -> enhanced -> database -> sparse -> dense -> mesh -> curvature / structplanes / traces
#   -> blast plan -> report
# Every step writes its JSON run report last (after its outputs are committed), and the next step
# depends on that report and on the step's parameter file CONFIG/<step>.json (read with --config):
# editing one parameter file re-runs that step and what depends on it, nothing else.
#
#   make -f workflows/face.mk                         one synthetic face in out/faces/face
#   make -f workflows/face.mk -j2 FACES="f1 f2 f3"    a campaign, two faces at a time
#   make -f workflows/face.mk SOURCE=photos FACES=f1  photos in out/faces/f1/scene/images with
#                                                     scene/camera.yml (no synth step)
# A step whose tool is not built is left out of the graph with a message; the steps after it use
# what exists: with densify and poisson the indices run on the face mesh reconstructed from the
# photos (poisson's config crops the cloud to the face in the tunnel frame); without them, on the
# true mesh of the synthetic face.
BIN ?= build/bin
OUT ?= out/faces
CONFIG ?= workflows/config
FACES ?= face
SOURCE ?= synth
# 1: the images go through `enhance` before matching (the paper's preprocessing).
ENHANCE ?= 1
Q ?= -q

have = $(wildcard $(BIN)/$(1))
skip = $(info face.mk: $(1) is not built (no $(1) in $(BIN)): skipped$(if $(2),; $(2)))
# A different seed per face, the same in every run and in the Snakefile: the POSIX cksum of its name.
seed = $$(printf %s '$(1)' | cksum | cut -d' ' -f1)

.PHONY: all clean-faces
.DELETE_ON_ERROR:
# Every step output is kept (pattern-rule chains would otherwise delete the "intermediate" reports).
.SECONDARY:
all: $(foreach f,$(FACES),$(OUT)/$(f)/report.html)

ifneq ($(call have,synth),)
else ifeq ($(SOURCE),synth)
  $(error face.mk: $(BIN)/synth is missing; build first (make build))
endif

# ---- source: the synthetic face (images, camera, markers, true mesh) or given photos
ifeq ($(SOURCE),synth)
$(OUT)/%/synth.json: $(CONFIG)/synth-face.json
	@echo "face.mk: $* synth" >&2
	@mkdir -p $(@D)
	$(BIN)/synth --config $< --seed $(call seed,$*) face -o $(OUT)/$*/scene $(Q) --report $@
SOURCE_STAMP = $(OUT)/%/synth.json
else
$(OUT)/%/scene/camera.yml:
	@test -d $(OUT)/$*/scene/images || { echo "face.mk: $(OUT)/$*/scene/images is missing (SOURCE=photos)" >&2; exit 1; }
	@echo "face.mk: $(OUT)/$*/scene/camera.yml is missing (run calibrate)" >&2; exit 1
SOURCE_STAMP = $(OUT)/%/scene/camera.yml
endif

# ---- enhance -> match -> sfm
ifeq ($(ENHANCE),1)
ifneq ($(call have,enhance),)
$(OUT)/%/enhance.json: $(SOURCE_STAMP) $(CONFIG)/enhance.json
	@echo "face.mk: $* enhance" >&2
	$(BIN)/enhance --config $(CONFIG)/enhance.json $(OUT)/$*/scene/images -o $(OUT)/$*/enhanced $(Q) --report $@
IMAGES_STAMP = $(OUT)/%/enhance.json
IMAGES = $(OUT)/$*/enhanced
else
$(call skip,enhance,matching the raw images)
endif
endif
IMAGES_STAMP ?= $(SOURCE_STAMP)
IMAGES ?= $(OUT)/$*/scene/images

# Each step runs only when its tool and the steps before it exist.
HAVE_MATCH := $(call have,match)
HAVE_SFM := $(if $(HAVE_MATCH),$(call have,sfm))
HAVE_DENSIFY := $(if $(HAVE_SFM),$(call have,densify))
HAVE_POISSON := $(if $(HAVE_DENSIFY),$(call have,poisson))

ifneq ($(HAVE_MATCH),)
$(OUT)/%/match.json: $(IMAGES_STAMP) $(CONFIG)/match.json
	@echo "face.mk: $* match" >&2
	$(BIN)/match --config $(CONFIG)/match.json $(IMAGES) -o $(OUT)/$*/database.db $(Q) --report $@
STEPS += match
else
$(call skip,match,no reconstruction)
endif

# sfm in metres in the tunnel frame from the marker detections and control points (synth writes
# both; with photos, put them beside the images as scene/marker_detections.csv and
# scene/control_points.csv; printed ArUco targets can instead be detected by sfm itself with
# --detect-markers DICT, docs/sfm.md).
ifneq ($(HAVE_SFM),)
$(OUT)/%/sfm.json: $(OUT)/%/match.json $(CONFIG)/sfm.json
	@echo "face.mk: $* sfm" >&2
	$(BIN)/sfm --config $(CONFIG)/sfm.json $(OUT)/$*/database.db --camera $(OUT)/$*/scene/camera.yml \
	  --detections $(OUT)/$*/scene/marker_detections.csv --control-points $(OUT)/$*/scene/control_points.csv \
	  --image-path $(IMAGES) -o $(OUT)/$*/sfm --png $(OUT)/$*/sfm_top.png $(Q) --report $@
STEPS += sfm
else ifneq ($(HAVE_MATCH),)
$(call skip,sfm,no sparse model)
endif

# ---- densify -> poisson: the face mesh from the photos
ifneq ($(HAVE_DENSIFY),)
$(OUT)/%/densify.json: $(OUT)/%/sfm.json $(CONFIG)/densify.json
	@echo "face.mk: $* densify" >&2
	$(BIN)/densify --config $(CONFIG)/densify.json $(OUT)/$*/sfm --images $(IMAGES) -o $(OUT)/$*/dense.ply $(Q) --report $@
STEPS += densify
else
$(call skip,densify,no dense cloud)
endif
ifneq ($(HAVE_POISSON),)
$(OUT)/%/poisson.json: $(OUT)/%/densify.json $(CONFIG)/poisson.json
	@echo "face.mk: $* poisson" >&2
	$(BIN)/poisson --config $(CONFIG)/poisson.json $(OUT)/$*/dense.ply --model $(OUT)/$*/sfm -o $(OUT)/$*/mesh.ply $(Q) --report $@
STEPS += poisson
endif
ifneq ($(HAVE_POISSON),)
MESH_STAMP = $(OUT)/%/poisson.json
MESH = $(OUT)/$*/mesh.ply
ONLY =
TRACES_MESH =
else
ifeq ($(call have,poisson),)
$(call skip,poisson,curvature / structplanes / traces run on the true mesh of the synthetic face)
else
$(info face.mk: poisson needs the dense cloud of densify: skipped; curvature / structplanes / traces run on the true mesh of the synthetic face)
endif
MESH_STAMP = $(SOURCE_STAMP)
MESH = $(OUT)/$*/scene/mesh.ply
ONLY = --only region=0
# config/traces.json averages the normals of a mesh reconstructed from photos; an exact mesh
# keeps its own (averaging there blurs the creases).
TRACES_MESH = --normal-radius-m 0
endif

# ---- the three indices
$(OUT)/%/curvature.json: $(MESH_STAMP) $(CONFIG)/curvature.json
	@echo "face.mk: $* curvature" >&2
	$(BIN)/curvature --config $(CONFIG)/curvature.json $(MESH) $(ONLY) -o $(OUT)/$*/curvature.ply \
	  --histogram-png $(OUT)/$*/curvature_hist.png --face-png $(OUT)/$*/curvature_face.png $(Q) --report $@
STEPS += curvature

$(OUT)/%/structplanes.json: $(MESH_STAMP) $(OUT)/%/curvature.json $(CONFIG)/structplanes.json
	@echo "face.mk: $* structplanes" >&2
	$(BIN)/structplanes --config $(CONFIG)/structplanes.json $(MESH) $(ONLY) --high-mask $(OUT)/$*/curvature.ply \
	  -o $(OUT)/$*/sets.ply --csv $(OUT)/$*/sets.csv --stereonet-png $(OUT)/$*/stereonet.png \
	  --face-png $(OUT)/$*/sets_face.png $(Q) --report $@
STEPS += structplanes

# Traces on the curvature output (its `curvature` vertex field); a synthetic face is checked
# against its true traces (recall / precision in the report).
ifneq ($(call have,traces),)
$(OUT)/%/traces.json: $(OUT)/%/curvature.json $(CONFIG)/traces.json
	@echo "face.mk: $* traces" >&2
	$(BIN)/traces --config $(CONFIG)/traces.json $(OUT)/$*/curvature.ply --obj $(OUT)/$*/traces.obj \
	  --csv $(OUT)/$*/traces.csv --png $(OUT)/$*/traces.png $(TRUTH_TRACES) $(TRACES_MESH) $(Q) --report $@
STEPS += traces
else
$(call skip,traces,no trace lines)
endif
TRUTH_TRACES = $(if $(filter synth,$(SOURCE)),--truth $(OUT)/$*/scene/traces.json)

# ---- the rule engine: the blast design adjusted from the three indices
ifneq ($(call have,blastrules),)
$(OUT)/%/blastrules.json: $(OUT)/%/curvature.json $(OUT)/%/structplanes.json \
    $(if $(call have,traces),$(OUT)/%/traces.json) $(CONFIG)/blastrules.json
	@echo "face.mk: $* blastrules" >&2
	$(BIN)/blastrules --config $(CONFIG)/blastrules.json --mesh $(OUT)/$*/curvature.ply \
	  --curvature $(OUT)/$*/curvature.json --structplanes $(OUT)/$*/structplanes.json \
	  $(if $(call have,traces),--traces $(OUT)/$*/traces.json) -o $(OUT)/$*/design_adjusted.json \
	  --html $(OUT)/$*/blastrules.html --png $(OUT)/$*/blast_layout.png $(Q) --report $@
STEPS += blastrules
else
$(call skip,blastrules,no adjusted design)
endif

# ---- the page
ifneq ($(call have,report),)
$(OUT)/%/report.html: $(foreach s,$(STEPS),$(OUT)/%/$(s).json) $(CONFIG)/report.json
	@echo "face.mk: $* report" >&2
	$(BIN)/report --config $(CONFIG)/report.json --kind face $(OUT)/$* -o $@ --png $(OUT)/$*/summary.png $(Q) \
	  --report $(OUT)/$*/report-run.json
else
$(OUT)/%/report.html: $(foreach s,$(STEPS),$(OUT)/%/$(s).json)
	@echo "face.mk: report is not built ($(BIN)/report missing): no page for $*; the step reports are in $(OUT)/$*" >&2
endif

clean-faces:
	rm -rf $(foreach f,$(FACES),$(OUT)/$(f))
