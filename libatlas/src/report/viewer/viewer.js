// ShapeAtlas report viewer: the interactive pages of a study report (report/interactive.h writes
// them). A classic script (no ES modules: browsers refuse those from file:// pages) on top of the
// vendored three.js bundle (global THREE, third_party/three). Data come as scripts too
// (data/*.js): the grid's triangles and sphere points, and surfaces as 16-bit quantised positions
// in base64, decoded here into Float32Arrays.
//
// Every page reports its state in #status for people and for the headless browser test:
// data-frames (frames drawn), data-errors (errors caught, listed in the element's text),
// data-webgl (1 when a WebGL context was made) and data-ms (ms from navigation start to the
// first frame).
(function () {
  "use strict";
  const A = (window.ATLAS = window.ATLAS || {});
  A.data = A.data || {};
  const errors = window.ATLAS_ERRORS || (window.ATLAS_ERRORS = []);
  let frames = 0, firstMs = -1, webgl = 0;

  function status() {
    const el = document.getElementById("status");
    if (!el) return;
    el.dataset.frames = String(frames);
    el.dataset.errors = String(errors.length);
    el.dataset.webgl = String(webgl);
    el.dataset.ms = String(Math.round(firstMs));
    el.textContent = errors.length ? "Errors: " + errors.join("; ") : frames ? "" : "Loading...";
  }
  function fail(message) {
    errors.push(String(message));
    status();
  }
  // the page's head script collects window errors, failed loads and console.error calls into
  // ATLAS_ERRORS (from before three.js loads); shown here when they happen
  window.addEventListener("error", function () { setTimeout(status, 0); }, true);
  const consoleError = console.error;
  console.error = function () {
    consoleError.apply(console, arguments);
    status();
  };
  function drew() {
    if (!frames) firstMs = performance.now();
    ++frames;
    status();
  }

  // ---- data -------------------------------------------------------------------------------
  function bytes(b64) {
    const s = atob(b64), out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }
  // positions of every surface of a data entry: Float32Array(frames * n * 3)
  function positions(d) {
    if (d.decoded) return d.decoded;
    const q = new Uint16Array(bytes(d.q).buffer), out = new Float32Array(q.length);
    const scale = [0, 1, 2].map(function (c) { return (d.hi[c] - d.lo[c]) / 65535; });
    for (let i = 0; i < q.length; ++i) out[i] = d.lo[i % 3] + q[i] * scale[i % 3];
    return (d.decoded = out);
  }
  let gridCache = null;
  function grid() {
    if (gridCache) return gridCache;
    const g = A.grid;
    if (!g) throw new Error("data/grid.js did not load");
    const faces = new Uint32Array(bytes(g.faces).buffer), sphere = new Float32Array(bytes(g.sphere).buffer);
    if (sphere.length !== 3 * g.n) throw new Error("grid: " + sphere.length / 3 + " sphere points for " + g.n + " nodes");
    const colours = new Float32Array(3 * g.n);  // correspondence colours: the node's point on S^2
    for (let i = 0; i < 3 * g.n; ++i) colours[i] = 0.5 + 0.5 * sphere[i];
    return (gridCache = { n: g.n, faces: faces, colours: colours });
  }
  // loads data/NAME.js (a script tag: works from file://) and calls back with ATLAS.data[NAME]
  A.load = function (name, done) {
    if (A.data[name]) return done(A.data[name]);
    const s = document.createElement("script");
    s.src = "data/" + name + ".js";
    s.onload = function () {
      if (!A.data[name]) return fail("data/" + name + ".js defined no data");
      done(A.data[name]);
    };
    s.onerror = function () { fail("cannot load data/" + name + ".js"); };
    document.head.appendChild(s);
  };

  // ---- rendering --------------------------------------------------------------------------
  function geometry(pos, frame) {
    const g = grid(), geo = new THREE.BufferGeometry();
    const p = new Float32Array(3 * g.n);
    p.set(pos.subarray(3 * g.n * frame, 3 * g.n * (frame + 1)));
    geo.setAttribute("position", new THREE.BufferAttribute(p, 3));
    geo.setAttribute("color", new THREE.BufferAttribute(g.colours, 3));
    geo.setIndex(new THREE.BufferAttribute(g.faces, 1));
    geo.computeVertexNormals();
    return geo;
  }
  // A canvas with `count` side-by-side viewports sharing one camera and its orbit controls, so
  // every surface turns with the others. scenes[i] is drawn in viewport i.
  function Stage(container, count, radius) {
    const width = Math.max(320, container.clientWidth || 900), height = Math.min(520, Math.max(260, Math.round(width / Math.max(count, 1.6))));
    const canvas = document.createElement("canvas");
    const gl = canvas.getContext("webgl2", { preserveDrawingBuffer: true, antialias: true });
    if (!gl) throw new Error("WebGL is not available in this browser: the PNG figures of index.html show the same results");
    webgl = 1;
    const renderer = new THREE.WebGLRenderer({ canvas: canvas, context: gl, antialias: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(width, height);
    renderer.setScissorTest(true);
    container.appendChild(canvas);
    const camera = new THREE.PerspectiveCamera(30, width / count / height, 0.01 * radius, 100 * radius);
    camera.up.set(0, 0, 1);
    const az = -Math.PI / 2, el = (20 * Math.PI) / 180, dist = radius / Math.sin((15 * Math.PI) / 180) * 1.05;
    camera.position.set(dist * Math.cos(el) * Math.cos(az), dist * Math.cos(el) * Math.sin(az), dist * Math.sin(el));
    camera.lookAt(0, 0, 0);
    const light = new THREE.DirectionalLight(0xffffff, 2.2);
    light.position.set(0.4, 0.3, 1);
    camera.add(light);
    const scenes = [];
    for (let i = 0; i < count; ++i) {
      const s = new THREE.Scene();
      s.background = new THREE.Color(0xffffff);
      s.add(new THREE.HemisphereLight(0xffffff, 0x666666, 1.2));
      scenes.push(s);
    }
    const controls = new THREE.OrbitControls(camera, canvas);
    controls.enableDamping = false;
    let pending = false;
    const stage = {
      scenes: scenes,
      material: new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.8, metalness: 0, side: THREE.DoubleSide }),
      plain: new THREE.MeshStandardMaterial({ color: 0xb8c4d6, roughness: 0.8, metalness: 0, side: THREE.DoubleSide }),
      render: function () {
        pending = false;
        const w = width / count;
        for (let i = 0; i < count; ++i) {
          scenes[i].add(camera);
          renderer.setViewport(i * w, 0, w, height);
          renderer.setScissor(i * w, 0, w, height);
          renderer.render(scenes[i], camera);
        }
        drew();
      },
      request: function () {
        if (!pending) { pending = true; requestAnimationFrame(stage.render); }
      },
    };
    controls.addEventListener("change", stage.request);
    return stage;
  }
  function radiusOf(d) {
    let r = 0;
    for (let c = 0; c < 3; ++c) r = Math.max(r, Math.abs(d.lo[c]), Math.abs(d.hi[c]));
    return Math.max(r * Math.sqrt(3) * 0.8, 1e-6);
  }
  function el(tag, parent, text) {
    const e = document.createElement(tag);
    if (text !== undefined) e.textContent = text;
    parent.appendChild(e);
    return e;
  }
  function colourToggle(parent, stage, meshes) {
    const label = el("label", parent);
    const box = el("input", label);
    box.type = "checkbox";
    box.checked = true;
    label.appendChild(document.createTextNode(" correspondence colours"));
    box.addEventListener("change", function () {
      meshes.forEach(function (m) { m.material = box.checked ? stage.material : stage.plain; });
      stage.request();
    });
  }
  function guard(f) {
    return function () {
      try { return f.apply(null, arguments); } catch (e) { fail(e && e.message ? e.message : e); }
    };
  }

  // Surfaces side by side (means, a symmetry result, the two ends of a pair): every surface of
  // data entry `name`, each in its viewport, labelled.
  A.sideBySide = guard(function (opts) {
    const view = document.getElementById(opts.view || "view");
    A.load(opts.data, guard(function (d) {
      const pos = positions(d);
      view.textContent = "";
      const stage = Stage(view, d.frames, radiusOf(d));
      const meshes = [];
      for (let i = 0; i < d.frames; ++i) {
        const m = new THREE.Mesh(geometry(pos, i), stage.material);
        stage.scenes[i].add(m);
        meshes.push(m);
      }
      const row = el("div", view);
      row.className = "labels";
      (d.labels || []).forEach(function (t) { el("span", row, t).style.width = 100 / d.frames + "%"; });
      colourToggle(el("div", view), stage, meshes);
      stage.render();
    }));
  });

  // A sequence of surfaces with a slider (a PCA mode over sigma, a geodesic over t) and, with
  // opts.play, a play button; between two stored surfaces the positions are blended linearly.
  A.sequence = guard(function (opts) {
    const view = document.getElementById(opts.view || "view");
    A.load(opts.data, guard(function (d) {
      const pos = positions(d), n = grid().n, params = d.params;
      view.textContent = "";
      const stage = Stage(view, 1, radiusOf(d));
      const geo = geometry(pos, 0), mesh = new THREE.Mesh(geo, stage.material);
      stage.scenes[0].add(mesh);
      const controls = el("div", view);
      controls.className = "controls";
      const label = el("label", controls, (opts.slider || "t") + " ");
      const slider = el("input", label);
      slider.type = "range";
      slider.min = String(params[0]);
      slider.max = String(params[params.length - 1]);
      slider.step = String((params[params.length - 1] - params[0]) / 200);
      const value = el("span", label);
      let t = opts.start !== undefined ? opts.start : params[0];
      function show(x) {
        t = Math.min(Math.max(x, params[0]), params[params.length - 1]);
        let k = 0;
        while (k + 2 < params.length && params[k + 1] < t) ++k;
        const w = params[k + 1] > params[k] ? (t - params[k]) / (params[k + 1] - params[k]) : 0;
        const p = geo.attributes.position.array, a = 3 * n * k, b = 3 * n * (k + 1);
        for (let i = 0; i < 3 * n; ++i) p[i] = (1 - w) * pos[a + i] + w * pos[b + i];
        geo.attributes.position.needsUpdate = true;
        geo.computeVertexNormals();
        slider.value = String(t);
        value.textContent = " " + t.toFixed(2) + (opts.unit || "");
        stage.request();
      }
      slider.addEventListener("input", guard(function () { show(parseFloat(slider.value)); }));
      if (opts.play) {
        const button = el("button", controls, "play");
        let playing = false, last = 0;
        const span = params[params.length - 1] - params[0], seconds = opts.seconds || 3;
        function step(now) {
          if (!playing) return;
          const dt = last ? (now - last) / 1000 : 0;
          last = now;
          let x = t + (span * dt) / seconds;
          if (x > params[params.length - 1]) x = params[0];
          show(x);
          requestAnimationFrame(step);
        }
        button.addEventListener("click", function () {
          playing = !playing;
          button.textContent = playing ? "pause" : "play";
          last = 0;
          if (playing) requestAnimationFrame(step);
        });
      }
      colourToggle(controls, stage, [mesh]);
      show(t);
      stage.render();
    }));
  });

  // The distance matrix as a heat map (ordered by class); a click on a cell opens the pair's
  // geodesic page when the atlas holds its path, and otherwise shows the two shapes side by side.
  A.matrix = guard(function (opts) {
    const M = A.matrixData;
    if (!M) throw new Error("data/distances.js did not load");
    const view = document.getElementById(opts.view || "view"), n = M.names.length;
    const cell = Math.max(3, Math.min(40, Math.floor(560 / Math.max(n, 1)))), margin = 12;
    const legend = el("p", view);
    Object.keys(M.classColours).forEach(function (c) {
      const s = el("span", legend, "\u25a0 " + c + "  ");
      s.style.color = M.classColours[c];
    });
    const canvas = el("canvas", view);
    canvas.width = canvas.height = n * cell + 2 * margin;
    canvas.style.cursor = "pointer";
    const info = el("p", view, "Click a cell.");
    const pair = el("div", view);
    pair.id = "pair";
    const ctx = canvas.getContext("2d");
    let dmax = 0;
    M.d.forEach(function (row) { row.forEach(function (v) { if (v !== null) dmax = Math.max(dmax, v); }); });
    for (let i = 0; i < n; ++i)
      for (let j = 0; j < n; ++j) {
        const v = M.d[i][j];
        ctx.fillStyle = v === null ? "#e6e6e6" : M.lut[Math.min(255, Math.round((255 * v) / (dmax || 1)))];
        ctx.fillRect(margin + j * cell, margin + i * cell, cell, cell);
      }
    for (let i = 0; i < n; ++i) {
      ctx.fillStyle = M.classColours[M.labels[i]] || "#888";
      ctx.fillRect(margin + i * cell, margin - 7, cell, 5);
      ctx.fillRect(margin - 7, margin + i * cell, 5, cell);
    }
    ctx.strokeStyle = "#ffffff";
    for (const key in M.geodesics) {  // pairs with a stored geodesic: outlined
      const ij = key.split(",").map(Number);
      ctx.strokeRect(margin + ij[1] * cell + 0.5, margin + ij[0] * cell + 0.5, cell - 1, cell - 1);
      ctx.strokeRect(margin + ij[0] * cell + 0.5, margin + ij[1] * cell + 0.5, cell - 1, cell - 1);
    }
    drew();
    function at(e) {
      const r = canvas.getBoundingClientRect();
      const j = Math.floor((e.clientX - r.left - margin) / cell), i = Math.floor((e.clientY - r.top - margin) / cell);
      return i >= 0 && j >= 0 && i < n && j < n ? [i, j] : null;
    }
    function describe(i, j) {
      const v = M.d[i][j];
      return M.names[i] + " (" + M.labels[i] + ") - " + M.names[j] + " (" + M.labels[j] + "): " +
        (v === null ? "not computed" : "distance " + v.toPrecision(4));
    }
    canvas.addEventListener("mousemove", function (e) {
      const p = at(e);
      canvas.title = p ? describe(p[0], p[1]) : "";
    });
    function open(p) {
      const page = M.geodesics[p[0] + "," + p[1]] || M.geodesics[p[1] + "," + p[0]];
      if (page) { window.location.href = page; return; }
      info.textContent = describe(p[0], p[1]) + ". The atlas holds no path for this pair (list it under report.geodesics); its two shapes:";
      pair.textContent = "";
      const a = M.shapes[p[0]], b = M.shapes[p[1]];
      if (!a || !b) { pair.textContent = "(shape data not written for this atlas size)"; return; }
      A.load(a, guard(function (da) {
        A.load(b, guard(function (db) {
          const key = a + "+" + b;
          A.data[key] = joined(da, db);
          A.sideBySide({ view: "pair", data: key });
        }));
      }));
    }
    canvas.addEventListener("click", guard(function (e) {
      const p = at(e);
      if (p) open(p);
    }));
    // a link to one pair: distances.html#pair=I,J (rows in the displayed order, from 0)
    const m = /^#pair=(\d+),(\d+)$/.exec(window.location.hash);
    if (m && +m[1] < n && +m[2] < n) open([+m[1], +m[2]]);
  });
  function joined(a, b) {  // two one-surface entries as one two-surface entry
    const pa = positions(a), pb = positions(b), out = new Float32Array(pa.length + pb.length);
    out.set(pa);
    out.set(pb, pa.length);
    const lo = [0, 1, 2].map(function (c) { return Math.min(a.lo[c], b.lo[c]); });
    const hi = [0, 1, 2].map(function (c) { return Math.max(a.hi[c], b.hi[c]); });
    return { frames: 2, lo: lo, hi: hi, decoded: out, labels: (a.labels || []).concat(b.labels || []) };
  }

  document.addEventListener("DOMContentLoaded", status);
})();
