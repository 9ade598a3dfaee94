#include "viewer_script.hpp"

namespace tk::report::detail {

const char* ViewerScript() {
  return R"JS(function (id, data) {
  var el = document.getElementById(id);
  var status = document.getElementById(id + '-status');
  function report(state, text) {
    document.body.dataset.tkViewer = state === 'ready' ? 'ready' : 'error: ' + text;
    if (status) {
      status.setAttribute('data-state', state === 'ready' ? 'ok' : 'error');
      status.textContent = text;
    }
  }
  function fail(msg) {
    if (el) {
      el.textContent = '3D view unavailable: ' + msg;
      el.className += ' tk-viewer-error';
    }
    report('error', msg);
    console.error('3D view unavailable: ' + msg);
  }
  if (!el || !data) { fail('no view element or no model'); return; }
  if (typeof THREE === 'undefined') { fail('three.js did not load'); return; }
  if (typeof THREE.OrbitControls === 'undefined') { fail('OrbitControls did not load'); return; }
  function decode(s, T) {
    var bin = atob(s), n = bin.length, bytes = new Uint8Array(n);
    for (var i = 0; i < n; ++i) bytes[i] = bin.charCodeAt(i);
    return new T(bytes.buffer);
  }
  function rgb(c) { return new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255); }
  var canvas = document.createElement('canvas');
  var gl = canvas.getContext('webgl') || canvas.getContext('experimental-webgl');
  if (!gl) { fail('this browser has no WebGL'); return; }
  var renderer = new THREE.WebGLRenderer({canvas: canvas, context: gl, antialias: true,
                                          preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  function size() {
    return data.height > 0 ? [el.clientWidth || 800, data.height]
                           : [window.innerWidth, window.innerHeight];
  }
  var wh = size();
  renderer.setSize(wh[0], wh[1]);
  renderer.setClearColor(rgb(data.background), 1);
  el.appendChild(canvas);
  var scene = new THREE.Scene();
  var camera = new THREE.PerspectiveCamera(data.fov, wh[0] / wh[1], data.radius / 500,
                                           data.radius * 200);
  scene.add(camera);
  if (data.lit) {
    scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    camera.add(new THREE.DirectionalLight(0xffffff, 0.6));
  }
  function render() { renderer.render(scene, camera); }
  var layered = [], pending = 0, drawn = false;
  function finish() {
    if (pending > 0 || drawn) return;
    drawn = true;
    render();
    if (document.body.dataset.tkViewer === undefined) report('ready', data.hint);
  }
  data.meshes.forEach(function (m) {
    var v = decode(m.vertices, Float32Array), f = decode(m.faces, Uint32Array);
    var g = new THREE.BufferGeometry();
    var params = {side: THREE.DoubleSide, color: rgb(m.colour)};
    if (m.layers.length > 0) {
      // Per-face colours need a vertex per face corner.
      var nf = f.length / 3, pos = new Float32Array(nf * 9), col = new Float32Array(nf * 9);
      for (var i = 0; i < nf; ++i) {
        for (var k = 0; k < 3; ++k) {
          var a = f[3 * i + k];
          for (var c = 0; c < 3; ++c) pos[9 * i + 3 * k + c] = v[3 * a + c];
        }
      }
      g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
      g.setAttribute('color', new THREE.BufferAttribute(col, 3));
      params.color = new THREE.Color(1, 1, 1);
      params.vertexColors = THREE.VertexColors;
      layered.push({data: m, geometry: g, colours: col, faces: nf});
    } else {
      g.setAttribute('position', new THREE.BufferAttribute(v, 3));
      if (m.uvs) g.setAttribute('uv', new THREE.BufferAttribute(decode(m.uvs, Float32Array), 2));
      if (m.vertex_colours) {
        var c8 = decode(m.vertex_colours, Uint8Array), cf = new Float32Array(c8.length);
        for (var j = 0; j < c8.length; ++j) cf[j] = c8[j] / 255;
        g.setAttribute('color', new THREE.BufferAttribute(cf, 3));
        params.vertexColors = THREE.VertexColors;
      }
      g.setIndex(new THREE.BufferAttribute(f, 1));
    }
    if (data.lit) g.computeVertexNormals();
    var material = data.lit ? new THREE.MeshLambertMaterial(params)
                            : new THREE.MeshBasicMaterial(params);
    if (m.texture >= 0) {
      pending += 1;
      new THREE.TextureLoader().load(data.textures[m.texture], function (t) {
        t.flipY = false;
        t.minFilter = THREE.LinearFilter;  // no mipmaps: WebGL 1 then takes any texture size
        t.generateMipmaps = false;
        material.map = t;
        material.needsUpdate = true;
        pending -= 1;
        render();
        finish();
      }, undefined, function () { fail('the texture of ' + m.name + ' did not load'); });
    }
    var mesh = new THREE.Mesh(g, material);
    mesh.name = m.name;
    scene.add(mesh);
  });
  data.lines.forEach(function (l) {
    var p = decode(l.points, Float32Array), seg = [], at = 0;
    l.counts.forEach(function (n) {
      for (var i = 0; i + 1 < n; ++i) {
        for (var k = 0; k < 6; ++k) seg.push(p[3 * (at + i) + k]);
      }
      at += n;
    });
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(seg), 3));
    var lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial(
        {color: rgb(l.colour), depthTest: false}));
    lines.renderOrder = 1;
    scene.add(lines);
  });
  var legend = document.getElementById(id + '-legend');
  function showLayer(index) {
    var names = [];
    layered.forEach(function (m) {
      var layers = m.data.layers, layer = layers[Math.min(index, layers.length - 1)];
      var c = decode(layer.colours, Uint8Array), out = m.colours;
      for (var i = 0; i < m.faces; ++i) {
        for (var k = 0; k < 3; ++k) {
          for (var j = 0; j < 3; ++j) out[9 * i + 3 * k + j] = c[3 * i + j] / 255;
        }
      }
      m.geometry.attributes.color.needsUpdate = true;
      if (names.length === 0) names = layer.legend;
    });
    if (legend) {
      legend.innerHTML = '';
      names.forEach(function (e) {
        var s = document.createElement('span');
        s.className = 'tk-swatch';
        s.style.background = 'rgb(' + e[1].join(',') + ')';
        legend.appendChild(s);
        legend.appendChild(document.createTextNode(' ' + e[0] + '  '));
      });
    }
  }
  var menu = document.getElementById(id + '-layer');
  if (menu) menu.addEventListener('change', function () { showLayer(+menu.value); render(); });
  showLayer(0);

  var controls = new THREE.OrbitControls(camera, canvas);
  controls.screenSpacePanning = true;
  function show(p) {
    camera.position.fromArray(p.eye);
    camera.up.fromArray(p.up);
    controls.target.fromArray(p.target);
    controls.update();
    render();
  }
  var bar = document.getElementById(id + '-presets');
  if (bar && data.presets.length > 1) {
    data.presets.forEach(function (p) {
      var b = document.createElement('button');
      b.textContent = p.name;
      b.onclick = function () { show(p); };
      bar.appendChild(b);
    });
  }
  show(data.presets[0]);
  controls.addEventListener('change', render);
  window.addEventListener('resize', function () {
    wh = size();
    renderer.setSize(wh[0], wh[1]);
    camera.aspect = wh[0] / wh[1];
    camera.updateProjectionMatrix();
    render();
  });
  finish();
})JS";
}

const char* ViewerPageShell() {
  return R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>@TITLE@</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; background: @BG@; font: 13px sans-serif; }
.tk-viewer-bar { position: absolute; top: 8px; left: 8px; z-index: 2; color: #ccc; }
.tk-viewer-bar button { margin-right: 4px; padding: 4px 10px; }
.tk-swatch { display: inline-block; width: 1em; height: 1em; vertical-align: middle; }
.tk-hint { display: none; }
#tk-viewer { position: absolute; top: 0; left: 0; right: 0; bottom: 0; }
#tk-viewer-status { position: absolute; bottom: 6px; left: 8px; color: #ccc; z-index: 2; }
</style>
<script>
// Any script error or console.error before or after the view starts shows in the status line.
(function () {
  var errors = [];
  function show(msg) {
    errors.push(String(msg));
    document.body.dataset.tkViewer = 'error: ' + errors.join(' | ');
    var s = document.getElementById('tk-viewer-status');
    if (s) {
      s.setAttribute('data-state', 'error');
      s.textContent = 'error: ' + errors.join(' | ');
    }
  }
  window.addEventListener('error', function (e) { show(e.message || 'script error'); });
  var original = console.error;
  console.error = function () {
    show(Array.prototype.slice.call(arguments).join(' '));
    original.apply(console, arguments);
  };
})();
</script>
</head>
<body>
@BAR@
<div id="tk-viewer"></div>
<div id="tk-viewer-status" data-state="loading">loading</div>
<script src="three.min.js"></script>
<script src="OrbitControls.js"></script>
<script src="model.js"></script>
<script>
(@SCRIPT@)('tk-viewer', window.TK_MODEL);
</script>
</body>
</html>
)HTML";
}

}  // namespace tk::report::detail
