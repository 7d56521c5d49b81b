// The report's 3D viewer (written to OUT/viewer/viewer.js by write_viewer in viewer.cpp; the
// scene's format is in lasercam/ws/viewer.hpp). A C++ raw string: the JavaScript between the
// delimiters is the file as written.
R"JS(// lasercam report: the 3D map viewer. three.js (libjs-three) and its OrbitControls,
// over window.LASERCAM_VIEWER_DATA (viewer_data.js). Without WebGL, or when a script did not
// load, it shows the static render instead and says why.
//
// URL hash: #view=AZ,EL,DIST[,TX,TY,TZ]&colour=rgb|height|intensity&size=PX&trajectory=0|1
// &graph=0|1 (degrees, metres; the target in map coordinates). The page's root element
// #viewer carries data-viewer="ok" once a frame is drawn, "fallback" (and data-why) when not.
(function () {
  'use strict';
  var root = document.getElementById('viewer');
  if (!root) return;
  var byId = function (id) { return document.getElementById(id); };

  function fallback(why) {
    root.setAttribute('data-viewer', 'fallback');
    root.setAttribute('data-why', why);
    byId('viewer-why').textContent = why + ' The static render of the map is shown instead.';
    byId('viewer-fallback').hidden = false;
    byId('viewer-canvas').hidden = true;
    root.querySelector('.viewer-bar').hidden = true;
  }

  if (!window.THREE || !THREE.OrbitControls) {
    return fallback('three.js did not load (viewer/three.min.js and viewer/OrbitControls.js beside report.html).');
  }
  var D = window.LASERCAM_VIEWER_DATA;
  if (!D) return fallback('The scene (viewer/viewer_data.js) did not load.');
  var probe = document.createElement('canvas');
  if (!window.WebGLRenderingContext ||
      !(probe.getContext('webgl') || probe.getContext('experimental-webgl'))) {
    return fallback('This browser has no WebGL (it is switched off, or there is no GPU driver), so the 3D viewer cannot run.');
  }

  function bytes(b64) {
    var s = atob(b64), u = new Uint8Array(s.length);
    for (var i = 0; i < s.length; ++i) u[i] = s.charCodeAt(i);
    return u;
  }

  // The points, and their three colourings (computed by the report as the static renders').
  var xyz = new Float32Array(bytes(D.xyz).buffer);
  var colours = { rgb: bytes(D.rgb), height: bytes(D.height) };
  if (D.intensity) colours.intensity = bytes(D.intensity);
  var cloud = new THREE.BufferGeometry();
  cloud.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
  cloud.setAttribute('color', new THREE.BufferAttribute(colours.rgb, 3, true));
  var pointMaterial = new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: THREE.VertexColors });
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  scene.add(new THREE.Points(cloud, pointMaterial));

  function flat(points) {
    var a = new Float32Array(3 * points.length);
    for (var i = 0; i < points.length; ++i) a.set(points[i].slice(0, 3), 3 * i);
    return a;
  }
  function line(points, colour) {
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(flat(points), 3));
    return new THREE.Line(g, new THREE.LineBasicMaterial({ color: colour }));
  }
  function markers(points, colour, size) {
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(flat(points), 3));
    return new THREE.Points(g, new THREE.PointsMaterial({ color: colour, size: size, sizeAttenuation: false }));
  }

  // The trajectory (estimate red, truth blue) and the pose graph: edges by class, poses dark,
  // flagged poses orange. Drawn over the points (no depth test), as the static plots are; the
  // trajectory last, its markers inside the graph's (the same poses, where both are given).
  var trajectory = new THREE.Group(), graph = new THREE.Group();
  if (D.truth.length > 1) trajectory.add(line(D.truth, 0x1e5ae6));
  if (D.trajectory.length > 1) trajectory.add(line(D.trajectory, 0xdc1e1e));
  if (D.trajectory.length) trajectory.add(markers(D.trajectory, 0xdc1e1e, 4));
  var edgeColour = { odometry: 0x3c3c3c, loop: 0x00aa3c, rejected: 0xdc00dc };
  Object.keys(edgeColour).forEach(function (cls) {
    var pts = [];
    D.edges.forEach(function (e) {
      if (e[2] === cls) pts.push(D.poses[e[0]], D.poses[e[1]]);
    });
    if (!pts.length) return;
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(flat(pts), 3));
    graph.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: edgeColour[cls] })));
  });
  var placed = D.poses.filter(function (p) { return p[3] && !p[4]; });
  var flagged = D.poses.filter(function (p) { return p[3] && p[4]; });
  if (placed.length) graph.add(markers(placed, 0x1e1e1e, 8));
  if (flagged.length) graph.add(markers(flagged, 0xff8c00, 11));
  [graph, trajectory].forEach(function (grp, k) {
    grp.traverse(function (o) {
      if (!o.material) return;
      o.material.depthTest = false;
      o.renderOrder = 1 + k;
    });
    scene.add(grp);
  });

  // The map's robust extent (1st and 99th percentiles of a sample, as the static renders
  // take it): what the default view frames.
  var n = xyz.length / 3, step = Math.max(1, Math.floor(n / 20000));
  var lo = [0, 0, 0], hi = [0, 0, 0];
  for (var a = 0; a < 3; ++a) {
    var v = [];
    for (var i = 0; i < n; i += step) v.push(xyz[3 * i + a]);
    v.sort(function (p, q) { return p - q; });
    if (v.length) {
      lo[a] = v[Math.floor(v.length / 100)];
      hi[a] = v[v.length - 1 - Math.floor(v.length / 100)];
    }
  }
  var centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  var radius = Math.max(0.5, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
  var fov = 50;  // vertical, degrees

  var box = byId('viewer-canvas');
  var renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  } catch (err) {
    return fallback('WebGL could not start (' + err.message + '), so the 3D viewer cannot run.');
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.domElement.tabIndex = 0;  // focusable: OrbitControls' arrow keys pan once it is clicked
  box.appendChild(renderer.domElement);
  var camera = new THREE.PerspectiveCamera(fov, 1, radius / 1000, radius * 50);
  camera.up.set(0, 0, 1);  // the map's z is up
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.screenSpacePanning = true;

  function render() {
    renderer.render(scene, camera);
    root.setAttribute('data-viewer', 'ok');
  }
  function resize() {
    var w = box.clientWidth || 800, h = box.clientHeight || 560;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }

  // The default view is the static renders' "perspective from the south-west".
  function look(az, el, dist, target) {
    var r = Math.PI / 180;
    controls.target.copy(target);
    camera.position.set(target.x + dist * Math.cos(el * r) * Math.cos(az * r),
                        target.y + dist * Math.cos(el * r) * Math.sin(az * r),
                        target.z + dist * Math.sin(el * r));
    controls.update();
  }
  // The distance at which the extent's box just fits the canvas seen from (az, el): each
  // corner, at (x right, y up, z towards the camera) from the centre, needs
  // dist >= z + |x| / tan(horizontal fov / 2) and dist >= z + |y| / tan(vertical fov / 2).
  function framing(az, el) {
    var r = Math.PI / 180;
    var back = new THREE.Vector3(Math.cos(el * r) * Math.cos(az * r), Math.cos(el * r) * Math.sin(az * r),
                                 Math.sin(el * r));
    var right = new THREE.Vector3().crossVectors(back.clone().negate(), camera.up).normalize();
    var up = new THREE.Vector3().crossVectors(right, back.clone().negate());
    var tv = Math.tan(fov * r / 2), th = tv * camera.aspect, dist = 0;
    for (var c = 0; c < 8; ++c) {
      var p = new THREE.Vector3(c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]).sub(centre);
      var z = p.dot(back);
      dist = Math.max(dist, z + Math.abs(p.dot(right)) / th, z + Math.abs(p.dot(up)) / tv);
    }
    return 1.05 * Math.max(dist, radius / 10);
  }
  function defaultView() {
    look(225, 35, framing(225, 35), centre);
  }

  var colourSelect = byId('viewer-colour'), sizeSlider = byId('viewer-size');
  var showTrajectory = byId('viewer-trajectory'), showGraph = byId('viewer-graph');
  function applyControls() {
    var mode = colours[colourSelect.value] ? colourSelect.value : 'rgb';
    cloud.setAttribute('color', new THREE.BufferAttribute(colours[mode], 3, true));
    pointMaterial.size = Number(sizeSlider.value) * (window.devicePixelRatio || 1);
    trajectory.visible = showTrajectory.checked;
    graph.visible = showGraph.checked;
    render();
  }

  // #view=AZ,EL,DIST[,TX,TY,TZ]&colour=...&size=...&trajectory=0|1&graph=0|1
  function applyHash() {
    var params = {};
    location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
      var i = kv.indexOf('=');
      if (i > 0) params[decodeURIComponent(kv.slice(0, i))] = decodeURIComponent(kv.slice(i + 1));
    });
    defaultView();
    if (params.view) {
      var p = params.view.split(',').map(Number);
      if (p.length >= 3 && p.every(isFinite)) {
        var t = p.length >= 6 ? new THREE.Vector3(p[3] - D.origin[0], p[4] - D.origin[1], p[5] - D.origin[2])
                              : centre;
        look(p[0], p[1], p[2], t);
      } else {
        console.warn('viewer: #view wants AZ,EL,DIST[,TX,TY,TZ], not ' + params.view);
      }
    }
    if (params.colour && colours[params.colour]) colourSelect.value = params.colour;
    if (params.size) sizeSlider.value = params.size;
    if (params.trajectory) showTrajectory.checked = params.trajectory !== '0';
    if (params.graph) showGraph.checked = params.graph !== '0';
    applyControls();
  }

  controls.addEventListener('change', render);
  [colourSelect, sizeSlider, showTrajectory, showGraph].forEach(function (el) {
    el.addEventListener('input', applyControls);
    el.addEventListener('change', applyControls);
  });
  byId('viewer-reset').addEventListener('click', function () { defaultView(); render(); });
  window.addEventListener('hashchange', applyHash);
  window.addEventListener('resize', resize);
  resize();
  applyHash();
})();
)JS"
