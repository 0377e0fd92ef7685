/* app.js — the one page of symray: controls built from the service's
 * parameter table (/openapi.json), a debounced render with stale requests
 * cancelled, look-around and zoom on the image, per-ray traces plotted on
 * canvases, and the canonical embed URL. Plain browser JavaScript, no build
 * step, no library; it talks only to the HTTP API of `symray serve`.
 */
'use strict';

(() => {
  /* ------------------------------------------------------------ the table */

  /* The scene fields as src/io/params.c declares them: used only until (or if
   * not) /openapi.json answers, which is the source of truth for ranges,
   * choices and defaults. Defaults are in the text form of `--set`. */
  const FALLBACK_PARAMS = [
    { path: 'rg', type: 'number', unit: 'length', min: 0, max: 1e6, def: '1',
      help: 'Schwarzschild radius rg = 2GM/c², the unit of every length here when it is 1; 0 gives flat space and straight rays.' },
    { path: 'observer.r', type: 'number', unit: 'length', min: 0, max: 1e9, exclusiveMin: true, def: '20',
      help: "Observer's Schwarzschild radial coordinate; must be greater than rg." },
    { path: 'observer.theta', type: 'number', unit: 'deg', min: 0, max: 180, def: '90',
      help: "Observer's colatitude: 0 on the +z axis, 90 in the equatorial plane." },
    { path: 'observer.phi', type: 'number', unit: 'deg', min: -360, max: 360, def: '0',
      help: "Observer's longitude about the z axis, from +x toward +y." },
    { path: 'camera.forward', type: 'vec3', min: -1e6, max: 1e6, nullable: true, def: 'null',
      help: "Viewing direction [x, y, z] in the hole's Cartesian axes; null looks straight at the hole." },
    { path: 'camera.up', type: 'vec3', min: -1e6, max: 1e6, def: '0,0,1',
      help: "Which way is up in the image, [x, y, z] in the hole's axes." },
    { path: 'camera.fov', type: 'number', unit: 'deg', min: 0, max: 179.9, exclusiveMin: true, def: '60',
      help: 'Horizontal field of view of the pinhole camera.' },
    { path: 'camera.width', type: 'integer', unit: 'px', min: 1, max: 16384, def: '640',
      help: 'Image width; width × height is also capped as a whole.' },
    { path: 'camera.height', type: 'integer', unit: 'px', min: 1, max: 16384, def: '360',
      help: 'Image height; width × height is also capped as a whole.' },
    { path: 'camera.samples', type: 'integer', unit: '', min: 1, max: 16, def: '1',
      help: 'Antialiasing: n × n rays per pixel, averaged.' },
    { path: 'sky.kind', type: 'enum', choices: ['stars', 'bsc', 'four-color', 'grid', 'image'], def: 'stars',
      help: "Background: embedded star field, Yale Bright Star Catalogue, the paper's four-colour sky, a 15-degree grid, or a stored image." },
    { path: 'sky.radius', type: 'number', unit: 'length', min: 0, max: 1e12, exclusiveMin: true, nullable: true, def: 'inf',
      help: 'Radius of the sky sphere where escaping rays are read; must be greater than observer.r; empty or inf puts the sky at infinity.' },
    { path: 'sky.image', type: 'string', max: 63, def: '',
      help: 'Name of a stored equirectangular sky for kind image.' },
    { path: 'integrator.method', type: 'enum', choices: ['yoshida6-grouped', 'yoshida4-grouped', 'suzuki5-grouped', 's2', 's4', 'rk4', 'gl4', 'dopri5', 'exact'],
      def: 'yoshida6-grouped', help: 'Integrator from the registry.' },
    { path: 'integrator.frame', type: 'enum', choices: ['planar', 'global'], def: 'planar',
      help: "planar: integrate in each ray's own orbit plane; global: the full spherical chart (has poles)." },
    { path: 'integrator.tau', type: 'number', unit: 'length', min: 0, max: 1e5, exclusiveMin: true, def: '0.04',
      help: "Step in the affine parameter: the fixed step, the hybrid policy's base step, or an adaptive method's first step. Not given, it is 0.04 rg and follows rg; given, it is an absolute length." },
    { path: 'integrator.step', type: 'enum', choices: ['fixed', 'hybrid'], def: 'hybrid',
      help: 'fixed: every step is tau (symplectic); hybrid: tau near the hole, growing with r far out.' },
    { path: 'integrator.tolerance', type: 'number', min: 1e-14, max: 0.1, def: '1e-10',
      help: 'Local error tolerance of adaptive methods.' },
    { path: 'integrator.iteration_tolerance', type: 'number', min: 1e-16, max: 1e-3, def: '1e-14',
      help: 'Fixed-point tolerance of implicit methods.' },
    { path: 'integrator.max_iterations', type: 'integer', min: 1, max: 1000, def: '50',
      help: 'Fixed-point iterations allowed per step of implicit methods.' },
    { path: 'integrator.max_steps', type: 'integer', unit: 'steps', min: 1, max: 1e8, def: '1000000',
      help: 'Step budget per ray; a ray that spends it ends as max-steps.' },
  ];

  /* Page-only fields: the view direction relative to looking at the hole.
   * They become camera.forward and camera.up (see viewVectors). */
  const VIEW_PARAMS = [
    { path: 'view.yaw', type: 'number', unit: 'deg', min: -180, max: 180, def: '0', page: true,
      help: 'Turn right (positive) or left of the direction to the hole.' },
    { path: 'view.pitch', type: 'number', unit: 'deg', min: -90, max: 90, def: '0', page: true,
      help: 'Look up (positive) or down from the direction to the hole.' },
    { path: 'view.roll', type: 'number', unit: 'deg', min: -180, max: 180, def: '0', page: true,
      help: "Tilt the camera's top to the right (positive): the scene turns counter-clockwise." },
  ];

  /* How the controls are grouped and labelled; the ranges, choices and
   * help come from the table. A table row not named here (a field added to
   * the service later) still gets a control, under "More fields". */
  const LAYOUT = [
    { id: 'g-hole', legend: 'Black hole and observer', rows: [
      ['rg', 'Schwarzschild radius'],
      ['observer.r', 'Distance r', { slider: 'log', lo: 1.02, hi: 1000 }],
      ['observer.theta', 'Colatitude θ', { slider: 'lin', lo: 0, hi: 180 }],
      ['observer.phi', 'Longitude φ', { slider: 'lin', lo: -180, hi: 180 }],
    ] },
    { id: 'g-view', legend: 'Where the camera looks', rows: [
      ['view.yaw', 'Yaw', { slider: 'lin', lo: -180, hi: 180 }],
      ['view.pitch', 'Pitch', { slider: 'lin', lo: -90, hi: 90 }],
      ['view.roll', 'Roll', { slider: 'lin', lo: -180, hi: 180 }],
      ['camera.fov', 'Field of view', { slider: 'log', lo: 0.01, hi: 179.9 }],
    ] },
    { id: 'g-image', legend: 'Image', rows: [
      ['camera.width', 'Width'],
      ['camera.height', 'Height'],
      ['camera.samples', 'Samples per side'],
      ['output', 'Output'],
      ['mode', 'Mode'],
      ['table_tolerance', 'Table tolerance'],
    ] },
    { id: 'g-sky', legend: 'Sky', rows: [
      ['sky.kind', 'Sky'],
      ['sky.image', 'Stored sky'],
      ['sky.radius', 'Sky radius'],
    ] },
    { id: 'g-integrator', legend: 'Integrator', rows: [
      ['integrator.method', 'Method'],
      ['integrator.frame', 'Frame'],
      ['integrator.step', 'Step policy'],
      ['integrator.tau', 'Step τ'],
      ['integrator.tolerance', 'Tolerance'],
    ], advanced: [
      ['integrator.iteration_tolerance', 'Iteration tolerance'],
      ['integrator.max_iterations', 'Max iterations'],
      ['integrator.max_steps', 'Max steps per ray'],
    ] },
  ];

  /* Fields the page derives (from view.*) instead of offering as controls. */
  const DERIVED = new Set(['camera.forward', 'camera.up']);
  const SIZES = [[320, 180], [480, 270], [640, 360], [960, 540], [1280, 720], [512, 512], [1024, 1024]];

  /* ------------------------------------------------------------- state */

  const $ = (sel, root = document) => root.querySelector(sel);
  const params = new Map();      // path -> info {path, type, unit, min, max, exclusiveMin, nullable, choices, def, help}
  const values = {};             // path -> text as typed (the `--set` form)
  let integrators = new Map();   // name -> {adaptive, implicit, frames, summary, order}
  let skies = { storage: false, stored: [] };
  let displayed = null;          // {values, W, H} of the image on screen
  let current = null;            // the render in flight: {ctl, job}
  let renderTimer = 0;
  let jobsAvailable = true;
  let skyNamePattern = /^[A-Za-z0-9][A-Za-z0-9_-]{0,62}$/; // replaced by PUT /v1/skies/{name}'s pattern
  const viewHistory = [];        // earlier views for "Back"
  let lastTrace = null;          // {pixel, values}

  const idOf = path => 'f-' + path.replace(/[^a-zA-Z0-9]+/g, '-');
  const num = path => Number(values[path]);

  /* ------------------------------------------------- reading /openapi.json */

  /* A table row from a JSON Schema (as OpenAPI documents hold them). */
  function infoFromSchema(path, schema, description) {
    let s = schema || {};
    let nullable = !!s.nullable;
    let type = s.type;
    for (const alt of ['oneOf', 'anyOf']) {
      if (Array.isArray(s[alt])) {
        const parts = s[alt].filter(x => x && x.type !== 'null');
        if (parts.length < s[alt].length) nullable = true;
        if (parts.length === 1) s = Object.assign({}, parts[0], { default: s.default ?? parts[0].default, description: s.description ?? parts[0].description });
        type = s.type;
      }
    }
    if (Array.isArray(type)) {
      if (type.includes('null')) nullable = true;
      type = type.find(t => t !== 'null');
    }
    /* The service writes the unit into the description: "... Unit: deg." */
    let help = description || s.description || '';
    const um = /\s*Unit: ([^.]+)\.\s*/.exec(help);
    if (um) help = help.replace(um[0], ' ').trim();
    const info = { path, nullable, unit: s['x-unit'] ?? s.unit ?? (um ? um[1] : ''), help };
    if (Array.isArray(s.enum)) {
      info.type = 'enum';
      info.choices = s.enum.filter(x => x !== null).map(String);
    } else if (type === 'array') {
      info.type = 'vec3';
      const it = s.items || {};
      info.min = it.minimum ?? s.minimum;
      info.max = it.maximum ?? s.maximum;
    } else if (type === 'integer') {
      info.type = 'integer';
    } else if (type === 'number') {
      info.type = 'number';
    } else {
      info.type = 'string';
      info.max = s.maxLength;
    }
    if (info.type === 'integer' || info.type === 'number') {
      if (typeof s.exclusiveMinimum === 'number') { info.min = s.exclusiveMinimum; info.exclusiveMin = true; }
      else { info.min = s.minimum; info.exclusiveMin = s.exclusiveMinimum === true; }
      info.max = typeof s.exclusiveMaximum === 'number' ? s.exclusiveMaximum : s.maximum;
    }
    if ('default' in s) info.def = defaultText(info, s.default);
    return info;
  }

  function defaultText(info, v) {
    if (v === null || v === undefined) return info.type === 'number' ? 'inf' : (info.type === 'vec3' ? 'null' : '');
    if (Array.isArray(v)) return v.join(',');
    return String(v);
  }

  /* The scene fields of an OpenAPI document: the query parameters of
   * GET /v1/render.png, or else the Scene schema walked to dotted paths. */
  function paramsFromOpenapi(doc) {
    const found = [];
    const op = doc && doc.paths && doc.paths['/v1/render.png'] && doc.paths['/v1/render.png'].get;
    for (const p of (op && op.parameters) || []) {
      const q = p.$ref ? resolveRef(doc, p.$ref) : p;
      if (q && q.in === 'query' && q.name) found.push(infoFromSchema(q.name, q.schema, q.description));
    }
    if (found.length) return found;
    const schemas = (doc && doc.components && doc.components.schemas) || {};
    const scene = schemas.Scene || schemas.scene;
    const walk = (s, prefix) => {
      if (!s) return;
      if (s.$ref) s = resolveRef(doc, s.$ref);
      for (const [k, v0] of Object.entries((s && s.properties) || {})) {
        const v = v0.$ref ? resolveRef(doc, v0.$ref) : v0;
        const path = prefix ? prefix + '.' + k : k;
        if (v && v.type === 'object' && v.properties) walk(v, path);
        else found.push(infoFromSchema(path, v, v && v.description));
      }
    };
    walk(scene, '');
    return found;
  }

  function resolveRef(doc, ref) {
    return ref.replace(/^#\//, '').split('/').reduce((o, k) => (o ? o[k] : undefined), doc);
  }

  /* ------------------------------------------------------ the view math
   *
   * The hole is at the origin; the observer at P = r (sinθ cosφ, sinθ sinφ,
   * cosθ). The base frame looks at the hole: f0 = −P/|P|, u0 = the part of
   * z = (0, 0, 1) orthogonal to f0 (x = (1, 0, 0) when the observer is on the
   * z axis, as the service does), right0 = f0 × u0. With yaw ψ (to the
   * right), pitch α (up) and roll ρ:
   *
   *   h       = cosψ f0 + sinψ right0                 (turned, still level)
   *   forward = cosα h + sinα u0
   *   u1      = −sinα h + cosα u0                      (the camera's up before roll)
   *   right1  = −sinψ f0 + cosψ right0 = forward × u1
   *   up      = cosρ u1 + sinρ right1
   *
   * The service builds right = normalize(forward × up), u = right × forward
   * (README, "Camera convention"), which gives right = cosρ right1 − sinρ u1
   * and u = up: a positive roll tilts the camera's top to the right. With
   * ψ = α = ρ = 0 the page sends neither vector (the service's defaults).
   * The inverse (for a scene that names forward and up) is viewFromVectors. */

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const add = (...vs) => vs.reduce((s, v) => [s[0] + v[0], s[1] + v[1], s[2] + v[2]], [0, 0, 0]);
  const norm = a => Math.hypot(a[0], a[1], a[2]);
  const unit = a => { const n = norm(a); return n > 0 ? scale(a, 1 / n) : a; };
  const RAD = Math.PI / 180;

  function baseFrame(v) {
    const th = Number(v['observer.theta']) * RAD, ph = Number(v['observer.phi']) * RAD;
    const f0 = [-Math.sin(th) * Math.cos(ph), -Math.sin(th) * Math.sin(ph), -Math.cos(th)];
    let up = [0, 0, 1];
    if (norm(cross(f0, up)) < 1e-9) up = [1, 0, 0];
    const u0 = unit(add(up, scale(f0, -dot(up, f0))));
    return { f0, u0, r0: cross(f0, u0) };
  }

  function viewVectors(v) {
    const b = baseFrame(v);
    const psi = Number(v['view.yaw'] || 0) * RAD, al = Number(v['view.pitch'] || 0) * RAD, rho = Number(v['view.roll'] || 0) * RAD;
    const h = add(scale(b.f0, Math.cos(psi)), scale(b.r0, Math.sin(psi)));
    const forward = add(scale(h, Math.cos(al)), scale(b.u0, Math.sin(al)));
    const u1 = add(scale(h, -Math.sin(al)), scale(b.u0, Math.cos(al)));
    const right1 = add(scale(b.f0, -Math.sin(psi)), scale(b.r0, Math.cos(psi)));
    const up = add(scale(u1, Math.cos(rho)), scale(right1, Math.sin(rho)));
    return { forward, up, u1, right1 };
  }

  /* yaw, pitch (deg) of a direction in the base frame. */
  function yawPitchOf(d, b) {
    d = unit(d);
    return {
      yaw: Math.atan2(dot(d, b.r0), dot(d, b.f0)) / RAD,
      pitch: Math.asin(Math.max(-1, Math.min(1, dot(d, b.u0)))) / RAD,
    };
  }

  /* yaw, pitch, roll (deg) from camera.forward and camera.up. */
  function viewFromVectors(v, forward, up) {
    const b = baseFrame(v);
    const f = unit(forward);
    const yp = yawPitchOf(f, b);
    const w = viewVectors(Object.assign({}, v, { 'view.yaw': yp.yaw, 'view.pitch': yp.pitch, 'view.roll': 0 }));
    let u = up;
    if (norm(cross(f, u)) < 1e-12 * norm(u)) u = [1, 0, 0];
    u = unit(add(u, scale(f, -dot(u, f))));
    return { yaw: yp.yaw, pitch: yp.pitch, roll: Math.atan2(dot(u, w.right1), dot(u, w.u1)) / RAD };
  }

  /* The camera the service builds for these values (README's convention). */
  function cameraOf(v) {
    const w = viewVectors(v);
    const f = unit(w.forward);
    let up = w.up;
    if (norm(cross(f, up)) < 1e-12) up = [1, 0, 0];
    const right = unit(cross(f, up));
    return { f, right, u: cross(right, f), t: Math.tan(Number(v['camera.fov']) * RAD / 2),
             W: Number(v['camera.width']), H: Number(v['camera.height']) };
  }

  /* The direction through image point (px, py), in pixels from the top left. */
  function directionAt(cam, px, py) {
    const a = cam.t * (2 * px / cam.W - 1), c = cam.t * (cam.H / cam.W) * (1 - 2 * py / cam.H);
    return unit(add(cam.f, scale(cam.right, a), scale(cam.u, c)));
  }

  /* Angular radius of the shadow seen by a static observer at r:
   * sin ψc = (b_c / r) √(1 − rg/r), b_c = (3√3/2) rg; beyond 90° inside the
   * photon sphere. null without a hole. */
  function shadowRadius(v) {
    const rg = Number(v.rg), r = Number(v['observer.r']);
    if (!(rg > 0) || !(r > rg)) return null;
    const s = Math.min(1, (1.5 * Math.sqrt(3) * rg / r) * Math.sqrt(1 - rg / r));
    const psi = Math.asin(s) / RAD;
    return r >= 1.5 * rg ? psi : 180 - psi;
  }

  /* Shortest decimal that keeps enough digits for the current zoom. */
  function fmt(x, digits) {
    if (!Number.isFinite(x)) return String(x);
    if (Math.abs(x) < 1e-15) return '0';
    const s = Number(x.toPrecision(digits));
    return String(s);
  }
  function viewDigits(v) {
    const pix = Number(v['camera.fov']) * RAD / Math.max(1, Number(v['camera.width']) || 1);
    const d = Math.ceil(-Math.log10(pix)) + 3;
    return Number.isFinite(d) ? Math.max(6, Math.min(17, d)) : 17;
  }

  /* -------------------------------------------------- scene from values */

  function isDefault(info, text) {
    if (text === undefined || text === null) return true;
    const t = String(text).trim();
    if (info.type === 'number' && info.nullable && (t === '' || /^(inf|\+inf|infinity|null)$/i.test(t)))
      return /^(inf|null)$/i.test(info.def) || info.def === '';
    if (t === info.def) return true;
    if ((info.type === 'number' || info.type === 'integer') && t !== '' && info.def !== '' &&
        Number.isFinite(Number(t)) && Number(t) === Number(info.def)) return true;
    if (info.type === 'vec3' && t !== '' && info.def.includes(',')) {
      const a = t.split(',').map(Number), b = info.def.split(',').map(Number);
      return a.length === 3 && a.every((x, i) => x === b[i]);
    }
    return false;
  }

  /* The scene's non-default fields as [path, text], sorted: the query of
   * GET /v1/render.png. The view becomes camera.forward/up. */
  function sceneEntries(v) {
    const out = [];
    for (const [path, info] of params) {
      if (info.page || DERIVED.has(path)) continue;
      let t = v[path];
      if (t === undefined || t === null) continue;
      t = String(t).trim();
      if (info.type === 'number' && info.nullable && t === '') t = 'inf';
      if (t === '' && info.type !== 'string') continue;
      if (path === 'integrator.tau' && tauFollows(v)) continue; /* the service's own 0.04 rg */
      if (!isDefault(info, t)) out.push([path, t]);
    }
    if (Number(v['view.yaw'] || 0) || Number(v['view.pitch'] || 0) || Number(v['view.roll'] || 0)) {
      const w = viewVectors(v), d = viewDigits(v);
      out.push(['camera.forward', w.forward.map(x => fmt(x, d)).join(',')]);
      const up = w.up.map(x => fmt(x, d)).join(',');
      if (!params.has('camera.up') || !isDefault(params.get('camera.up'), up)) out.push(['camera.up', up]);
    }
    out.sort((a, b) => (a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : 0));
    return out;
  }

  function queryOf(v) {
    return sceneEntries(v).map(([k, t]) => encodeURIComponent(k) + '=' + encodeURIComponent(t).replace(/%2C/g, ',')).join('&');
  }

  /* The same scene as a JSON object (POST /v1/trace, /v1/jobs). A value that
   * does not parse is sent as typed, so the service names the field. */
  function sceneJson(v) {
    const root = {};
    for (const [path, t] of sceneEntries(v)) {
      const info = params.get(path) || { type: 'string' };
      let val = t;
      if (info.type === 'number' || info.type === 'integer') {
        if (info.nullable && /^(inf|\+inf|infinity|null)$/i.test(t)) val = null;
        else if (t !== '' && Number.isFinite(Number(t))) val = Number(t);
      } else if (info.type === 'vec3') {
        if (/^null$/i.test(t)) val = null;
        else {
          const parts = t.replace(/^\[|\]$/g, '').split(',').map(s => s.trim());
          if (parts.length === 3 && parts.every(s => s !== '' && Number.isFinite(Number(s)))) val = parts.map(Number);
        }
      }
      const keys = path.split('.');
      let o = root;
      for (const k of keys.slice(0, -1)) o = o[k] = o[k] || {};
      o[keys[keys.length - 1]] = val;
    }
    return root;
  }

  /* -------------------------------------------------------- building controls */

  function el(tag, attrs = {}, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = v;
      else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v === true ? '' : v);
    }
    for (const k of kids) if (k) e.append(k);
    return e;
  }

  function rangeText(info) {
    if (info.type === 'enum') return '';
    if (info.type === 'string') return info.max ? `at most ${info.max} characters` : '';
    if (info.min === undefined && info.max === undefined) return '';
    const lo = info.min === undefined ? '−∞' : String(info.min), hi = info.max === undefined ? '∞' : String(info.max);
    return `${info.exclusiveMin ? '(' : '['}${lo}, ${hi}]`;
  }

  const sliderOf = {};   // path -> {input, map}

  function buildField(path, label, opts = {}) {
    const info = params.get(path);
    if (!info) return null;
    const id = idOf(path);
    /* Lengths share one unit (rg's, when rg = 1): no suffix for them. */
    const unitText = info.unit && info.unit !== 'length' ? info.unit.replace(/^deg$/, '°') : '';
    const help = el('span', { class: 'help', id: id + '-help' },
      el('code', { text: info.page ? 'page control' : path }), ' — ',
      [info.help, rangeText(info) && `Allowed: ${rangeText(info)}.`].filter(Boolean).join(' '));
    const err = el('span', { class: 'error', id: id + '-error', role: 'alert' });
    const wrap = el('div', { class: 'field', 'data-path': path });
    const lab = el('label', { for: id, title: info.page ? label : path }, el('span', { class: 'name', text: label }));
    wrap.append(lab);
    let input;
    const described = `${id}-help ${id}-error`;
    if (info.type === 'enum') {
      input = el('select', { id, name: path, 'aria-describedby': described });
      fillChoices(input, info.choices, path);
      input.addEventListener('change', () => { setValue(path, input.value, 'select'); scheduleRender(0); });
    } else {
      const numeric = info.type === 'number' || info.type === 'integer';
      const nullableNum = info.type === 'number' && info.nullable;
      input = el('input', {
        id, name: path, type: numeric && !nullableNum ? 'number' : 'text',
        step: info.type === 'integer' ? '1' : (numeric ? 'any' : undefined),
        inputmode: numeric ? 'decimal' : undefined,
        placeholder: nullableNum ? 'inf' : undefined,
        min: numeric && !nullableNum && info.min !== undefined && !info.exclusiveMin ? String(info.min) : undefined,
        max: numeric && !nullableNum && info.max !== undefined ? String(info.max) : undefined,
        autocomplete: 'off', spellcheck: 'false', 'aria-describedby': described,
      });
      input.addEventListener('input', () => {
        if (input.validity && input.validity.badInput) { fieldError(path, `${label}: type a number.`); return; }
        fieldError(path, '');
        setValue(path, input.value, 'input');
        scheduleRender(450);
      });
      input.addEventListener('keydown', e => { if (e.key === 'Enter') { e.preventDefault(); scheduleRender(0); } });
    }
    const row = el('div', { class: 'inputs' }, input);
    if (unitText || opts.slider) row.append(el('span', { class: 'unit', text: unitText }));
    if (opts.slider) {
      const map = opts.slider === 'log'
        ? { to: x => (Math.log(x) - Math.log(opts.lo)) / (Math.log(opts.hi) - Math.log(opts.lo)), from: s => Math.exp(Math.log(opts.lo) + s * (Math.log(opts.hi) - Math.log(opts.lo))) }
        : { to: x => (x - opts.lo) / (opts.hi - opts.lo), from: s => opts.lo + s * (opts.hi - opts.lo) };
      const slider = el('input', { type: 'range', min: '0', max: '1000', step: '1', class: 'slider',
        'aria-label': `${label} (slider)`, 'aria-describedby': id + '-help' });
      slider.addEventListener('input', () => {
        let x = map.from(Number(slider.value) / 1000);
        if (path === 'observer.r') x *= Math.max(Number(values.rg) || 1, 1e-9);
        const t = fmt(x, x < 10 ? 3 : 4);
        setValue(path, t, 'slider');
        applyPreview();
        scheduleRender(200);
      });
      sliderOf[path] = { input: slider, map };
      row.prepend(slider);
      row.classList.add('with-slider');
      wrap.append(row);
    } else {
      wrap.append(row);
    }
    wrap.append(help, err);
    return wrap;
  }

  function fillChoices(select, choices, path) {
    const keep = values[path];
    select.replaceChildren();
    for (const c of choices) {
      const m = path === 'integrator.method' && integrators.get(c);
      const text = m && m.summary ? `${c} — ${m.summary}` : c;
      select.append(el('option', { value: c, text: text.length > 70 ? text.slice(0, 68) + '…' : text }));
    }
    if (keep !== undefined) select.value = keep;
  }

  function buildControls() {
    const form = $('#controls');
    form.replaceChildren();
    const placed = new Set();
    for (const g of LAYOUT) {
      const fs = el('fieldset', { id: g.id }, el('legend', { text: g.legend }));
      let count = 0;
      for (const [path, label, opts] of g.rows) {
        const f = buildField(path, label, opts);
        placed.add(path);
        if (f) { fs.append(f); count++; }
      }
      if (g.id === 'g-image') fs.insertBefore(sizePicker(), fs.querySelector('.field'));
      if (g.id === 'g-sky') { fs.append(uploadWidget()); count++; }
      if (g.id === 'g-view') fs.append(el('p', { class: 'help', text: 'Yaw and pitch turn the camera away from the hole; the page sends them as camera.forward and camera.up.' }));
      if (g.advanced) {
        const det = el('details', { class: 'advanced' }, el('summary', { text: 'Advanced' }));
        for (const [path, label, opts] of g.advanced) {
          const f = buildField(path, label, opts);
          placed.add(path);
          if (f) det.append(f);
        }
        fs.append(det);
      }
      if (count) form.append(fs);
    }
    const rest = [...params.keys()].filter(p => !placed.has(p) && !DERIVED.has(p) && !params.get(p).page);
    if (rest.length) {
      const fs = el('fieldset', { id: 'g-more' }, el('legend', { text: 'More fields' }));
      for (const p of rest) fs.append(buildField(p, p.split('.').pop().replace(/_/g, ' ')));
      form.append(fs);
    }
    form.addEventListener('submit', e => { e.preventDefault(); scheduleRender(0); });
  }

  function sizePicker() {
    const sel = el('select', { id: 'size-preset', 'aria-label': 'Image size preset' });
    sel.append(el('option', { value: '', text: 'Choose a size…' }));
    for (const [w, h] of SIZES) sel.append(el('option', { value: `${w}x${h}`, text: `${w} × ${h}` }));
    sel.addEventListener('change', () => {
      if (!sel.value) return;
      const [w, h] = sel.value.split('x');
      setValue('camera.width', w); setValue('camera.height', h);
      sel.value = '';
      scheduleRender(0);
    });
    return el('div', { class: 'field' }, el('label', { for: 'size-preset' }, el('span', { class: 'name', text: 'Size' })), el('div', { class: 'inputs' }, sel));
  }

  function uploadWidget() {
    const box = el('div', { class: 'upload', id: 'sky-upload-box' });
    const file = el('input', { type: 'file', id: 'sky-file', accept: 'image/png,image/jpeg,image/webp', 'aria-describedby': 'sky-upload-status' });
    const name = el('input', { type: 'text', id: 'sky-name', autocomplete: 'off', spellcheck: 'false',
      pattern: skyNamePattern.source.replace(/^\^|\$$/g, ''), placeholder: 'my-panorama', 'aria-describedby': 'sky-upload-status' });
    const btn = el('button', { type: 'button', id: 'sky-upload', text: 'Upload' });
    const status = el('span', { class: 'help', id: 'sky-upload-status', role: 'status',
      text: 'An equirectangular panorama (2:1, longitude across, the +z pole at the top); PNG, or JPEG/WebP converted to PNG here.' });
    file.addEventListener('change', () => {
      const f = file.files && file.files[0];
      if (f && !name.value) name.value = f.name.replace(/\.[^.]*$/, '').replace(/[^A-Za-z0-9_-]+/g, '-').replace(/^[^A-Za-z0-9]+/, '').slice(0, 63) || 'sky';
    });
    btn.addEventListener('click', () => uploadSky(file, name, status, btn));
    box.append(
      el('div', { class: 'field' }, el('label', { for: 'sky-file' }, el('span', { class: 'name', text: 'Upload a panorama' })), file),
      el('div', { class: 'field' }, el('label', { for: 'sky-name' }, el('span', { class: 'name', text: 'Store it as' })),
        el('div', { class: 'inputs' }, name, btn)),
      status);
    return box;
  }

  async function uploadSky(file, name, status, btn) {
    const f = file.files && file.files[0];
    if (!f) { status.textContent = 'Choose an image file first.'; return; }
    if (!skyNamePattern.test(name.value)) {
      status.textContent = `The name must match ${skyNamePattern.source}: a letter or digit first, then letters, digits, “_”, “.” or “-” (no “..”).`;
      name.focus();
      return;
    }
    btn.disabled = true;
    status.textContent = 'Uploading…';
    try {
      let body = f;
      if (f.type !== 'image/png') body = await toPng(f);
      const res = await fetch('v1/skies/' + encodeURIComponent(name.value), { method: 'PUT', headers: { 'Content-Type': 'image/png' }, body });
      if (!res.ok) {
        const p = await problemOf(res);
        status.textContent = `Not stored: ${p.detail || p.title}`;
        return;
      }
      status.textContent = `Stored as “${name.value}”.`;
      await loadSkies();
      setValue('sky.kind', 'image');
      setValue('sky.image', name.value);
      scheduleRender(0);
    } catch (e) {
      status.textContent = `Upload failed: ${e.message}`;
    } finally {
      btn.disabled = false;
    }
  }

  /* A JPEG or WebP panorama as PNG bytes (the service stores PNG only). */
  async function toPng(f) {
    const bmp = await createImageBitmap(f);
    const c = document.createElement('canvas');
    c.width = bmp.width; c.height = bmp.height;
    c.getContext('2d').drawImage(bmp, 0, 0);
    return new Promise((ok, bad) => c.toBlob(b => (b ? ok(b) : bad(new Error('could not convert to PNG'))), 'image/png'));
  }

  /* ------------------------------------------------------- values <-> controls */

  /* The service's default step is 0.04 rg when integrator.tau is not given
   * (it follows rg); a tau the user typed is an absolute length. The field
   * follows rg while it shows the rg-following value. */
  function followingTau(rg) {
    const t = params.get('integrator.tau'), r = params.get('rg');
    const perRg = t && r && Number(r.def) > 0 ? Number(t.def) / Number(r.def) : NaN;
    if (!Number.isFinite(perRg) || !(Number(rg) >= 0)) return NaN;
    return Number(rg) > 0 ? Math.min(perRg * Number(rg), t.max ?? Infinity) : Number(t.def); /* as the service */
  }
  function tauFollows(v) {
    const want = followingTau(v.rg), t = Number(v['integrator.tau']);
    return Number.isFinite(want) && Math.abs(t - want) <= 1e-9 * want;
  }

  function setValue(path, text, from) {
    const followed = path === 'rg' && tauFollows(values);
    values[path] = text === undefined || text === null ? '' : String(text);
    if (followed && Number.isFinite(followingTau(values.rg))) setValue('integrator.tau', fmt(followingTau(values.rg), 12), 'rg');
    const input = document.getElementById(idOf(path));
    if (input && from !== 'input' && from !== 'select') {
      if (input.tagName === 'SELECT' && ![...input.options].some(o => o.value === values[path]) && values[path] !== '')
        input.append(el('option', { value: values[path], text: values[path] }));
      input.value = values[path];
    }
    const s = sliderOf[path];
    if (s && from !== 'slider') {
      let x = Number(values[path]);
      if (path === 'observer.r') x /= Math.max(Number(values.rg) || 1, 1e-9);
      if (Number.isFinite(x) && x > 0 || path !== 'observer.r') s.input.value = String(Math.round(1000 * Math.max(0, Math.min(1, s.map.to(x)))) || 0);
    }
    if (path === 'rg' && sliderOf['observer.r']) setValue('observer.r', values['observer.r'], 'rg');
    applyVisibility();
  }

  function applyVisibility() {
    const show = (path, on) => {
      const f = document.querySelector(`.field[data-path="${path}"]`);
      if (f) f.hidden = !on;
    };
    const m = integrators.get(values['integrator.method']) || {};
    show('sky.image', values['sky.kind'] === 'image');
    show('integrator.tolerance', !!m.adaptive);
    show('integrator.iteration_tolerance', !!m.implicit);
    show('integrator.max_iterations', !!m.implicit);
    show('table_tolerance', !params.has('mode') || values.mode === 'table');
    const tau = document.querySelector('.field[data-path="integrator.tau"] .name');
    if (tau) tau.textContent = m.adaptive ? 'First step τ' : (values['integrator.step'] === 'hybrid' ? 'Base step τ' : 'Step τ');
    const frame = document.getElementById(idOf('integrator.frame'));
    if (frame && m.frames) for (const o of frame.options) o.disabled = !m.frames.includes(o.value);
    const fr = values['integrator.frame'];
    for (const cb of document.querySelectorAll('#trace-methods input')) {
      const mm = integrators.get(cb.value);
      const ok = !mm || !mm.frames || mm.frames.includes(fr);
      cb.disabled = !ok;
      cb.parentElement.title = ok ? (mm && mm.summary) || '' : `${cb.value} does not integrate in the ${fr} frame`;
    }
    const nested = $('#nested-next');
    if (nested) nested.disabled = shadowRadius(values) === null;
  }

  /* ------------------------------------------------------------ rendering */

  function scheduleRender(delay) {
    clearTimeout(renderTimer);
    saveHash();
    updateEmbed();
    applyPreview();
    renderTimer = setTimeout(render, delay);
  }

  function cancelCurrent() {
    if (!current) return;
    current.ctl.abort();
    if (current.job) fetch(current.job, { method: 'DELETE' }).catch(() => {});
    current = null;
  }

  async function problemOf(res) {
    const type = res.headers.get('Content-Type') || '';
    try {
      if (/json/.test(type)) return await res.json();
      const text = await res.text();
      return { status: res.status, title: res.statusText || `HTTP ${res.status}`, detail: text.slice(0, 300) };
    } catch (e) {
      return { status: res.status, title: `HTTP ${res.status}`, detail: '' };
    }
  }

  const rays = v => Number(v['camera.width']) * Number(v['camera.height']) * Number(v['camera.samples']) ** 2;

  /* How long a render will take, to choose between GET (answers at once)
   * and the jobs API (a progress bar). Table mode traces a few hundred rays
   * whatever the image size; direct mode (also table mode in the global
   * frame, which has no table) traces every pixel, and its steps per ray
   * are estimated as the service does (srv_steps_per_ray): 2 (R + r0) / τ
   * for a fixed step, about 1000 otherwise. The speed is measured. */
  const effectiveMode = v => (v.mode === 'direct' || v['integrator.frame'] === 'global' || !params.has('mode') ? 'direct' : 'table');
  function stepsPerRay(v) {
    const m = integrators.get(v['integrator.method']) || {};
    if (Number(v.rg) === 0 || v['integrator.method'] === 'exact') return 1;
    let per = 1000;
    if (v['integrator.step'] === 'fixed' && !m.adaptive) {
      const R = Number(v['sky.radius']), r0 = Number(v['observer.r']);
      per = Math.ceil(2 * ((Number.isFinite(R) && R > 0 ? R : 4 * r0) + r0) / Number(v['integrator.tau']));
    }
    return Math.min(per, Number(v['integrator.max_steps']) || per);
  }
  const speed = { stepsPerSecond: 2e6, tableSeconds: 0.3 };
  function predictSeconds(v) {
    if (effectiveMode(v) === 'table') return speed.tableSeconds;
    return rays(v) * stepsPerRay(v) / speed.stepsPerSecond;
  }
  function learnSpeed(v, headers, seconds) {
    const steps = Number(headers.get('X-Symray-Steps'));
    const ms = serverTiming(headers);
    if (isCacheHit(headers)) return;
    if (effectiveMode(v) === 'table') speed.tableSeconds = ms ? ms / 1000 : seconds;
    else if (steps > 0 && ms > 50) speed.stepsPerSecond = steps / (ms / 1000);
  }

  async function render() {
    cancelCurrent();
    const v = Object.assign({}, values);
    const token = { ctl: new AbortController(), job: null, started: performance.now() };
    current = token;
    const busyTimer = setTimeout(() => token === current && showBusy(true, null, 'Rendering…'), 150);
    try {
      let result;
      if (jobsAvailable && predictSeconds(v) > 2) result = await renderJob(v, token);
      else {
        result = await renderDirect(v, token);
        const pb = result.problem, lim = pb && pb.limit;
        /* Over the immediate budget (422 max-cost) or past the deadline (504): a job may take longer. */
        if (jobsAvailable && pb && ((pb.status === 422 && lim && /max-cost/.test(lim.name || '')) || pb.status === 504)) {
          showBusy(true, 0, pb.status === 504 ? 'That took too long for one request: rendering as a job…' : 'Too large to render at once: rendering as a job…');
          result = await renderJob(v, token);
          if (!result.problem) result.tooCostlyForGet = true;
        }
      }
      if (token !== current) return;
      if (result.problem) { showProblem(result.problem); return; }
      const seconds = (performance.now() - token.started) / 1000;
      learnSpeed(v, result.headers, seconds);
      await showImage(result, v, seconds);
    } catch (e) {
      if (e.name === 'AbortError' || token !== current) return;
      showMessage(`The service could not be reached (${e.message}). Is symray serve running?`);
    } finally {
      clearTimeout(busyTimer);
      if (token === current) { showBusy(false); current = null; }
    }
  }

  /* GET /v1/render.png. A busy service (503, or 429: this client's renders
   * at the cap, e.g. while aborted ones wind down) says when to come back:
   * wait that long, up to three times, unless a newer render replaces this. */
  async function renderDirect(v, token) {
    const q = queryOf(v);
    for (let attempt = 0; ; attempt++) {
      const res = await fetch('v1/render.png' + (q ? '?' + q : ''), { signal: token.ctl.signal });
      if (res.ok) return { blob: await res.blob(), headers: res.headers };
      const retry = Number(res.headers.get('Retry-After'));
      if ((res.status === 503 || res.status === 429) && retry > 0 && attempt < 3) {
        await res.body?.cancel?.();
        showBusy(true, null, `The service is busy: trying again in ${retry} s…`);
        await new Promise(ok => setTimeout(ok, Math.min(retry, 5) * 1000));
        if (token !== current) throw Object.assign(new Error('stale'), { name: 'AbortError' });
        continue;
      }
      return { problem: await problemOf(res) };
    }
  }

  /* POST /v1/jobs, poll GET /v1/jobs/{id} for state and progress, fetch
   * image_url when done; a stale job is DELETEd (cancelCurrent). */
  async function renderJob(v, token) {
    const res = await fetch('v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(sceneJson(v)), signal: token.ctl.signal });
    if (res.status === 404 || res.status === 405) { jobsAvailable = false; return renderDirect(v, token); }
    if (!res.ok) return { problem: await problemOf(res) };
    let job = await res.json().catch(() => ({}));
    const url = job.url || res.headers.get('Location') || (job.id !== undefined ? `/v1/jobs/${job.id}` : null);
    if (!url) return { problem: { title: 'The job has no address', detail: 'POST /v1/jobs answered without a Location or url.' } };
    token.job = url;
    showBusy(true, 0, 'Queued…');
    for (;;) {
      const state = String(job.state || '');
      const p = Number(job.progress);
      if (state === 'done') break;
      if (state === 'failed') return { problem: job.error || { title: 'The job failed', detail: '' } };
      showBusy(true, Number.isFinite(p) ? p : null, state === 'queued' ? 'Queued…' : `Rendering… ${Number.isFinite(p) ? Math.round(p * 100) + ' %' : ''}`);
      await new Promise(ok => setTimeout(ok, 250));
      if (token !== current) throw Object.assign(new Error('stale'), { name: 'AbortError' });
      const st = await fetch(url, { signal: token.ctl.signal });
      if (!st.ok) return { problem: await problemOf(st) };
      job = await st.json();
    }
    const img = await fetch(job.image_url || url.replace(/\/$/, '') + '/image.png', { signal: token.ctl.signal });
    if (!img.ok) return { problem: await problemOf(img) };
    const blob = await img.blob();
    fetch(url, { method: 'DELETE' }).catch(() => {}); /* we have the image: free the job's place */
    token.job = null;
    return { blob, headers: img.headers, renderMs: job.render_ms, canonical: job.canonical_url };
  }

  let objectUrl = null;
  async function showImage(result, v, seconds) {
    const img = $('#view');
    const url = URL.createObjectURL(result.blob);
    const loaded = new Promise(ok => { img.onload = ok; img.onerror = ok; });
    img.src = url;
    await loaded;
    if (objectUrl) URL.revokeObjectURL(objectUrl);
    objectUrl = url;
    displayed = { values: v, W: Number(v['camera.width']), H: Number(v['camera.height']) };
    img.dataset.query = queryOf(v); /* which scene is on screen (the browser test reads it) */
    $('#viewport').style.aspectRatio = `${displayed.W} / ${displayed.H}`;
    img.alt = describeScene(v);
    clearErrors();
    applyPreview();
    const h = result.headers;
    const canon = h.get('Content-Location') || result.canonical;
    if (canon && !result.tooCostlyForGet) updateEmbed(canon);
    else updateEmbed(null, result.tooCostlyForGet);
    const parts = [`${displayed.W} × ${displayed.H}`];
    const server = serverTiming(h) ?? result.renderMs;
    parts.push(server !== null && server !== undefined ? `rendered in ${fmtSeconds(server / 1000)}` : fmtSeconds(seconds));
    const mode = h.get('X-Symray-Mode');
    const table = /table;desc="?([a-z]+)/.exec(h.get('Server-Timing') || '');
    const why = h.get('X-Symray-Mode-Reason');
    if (mode) parts.push(mode === 'table' ? `deflection table${table ? ` (${table[1]})` : ''}` : `every pixel traced${why ? ` (${why})` : ''}`);
    const err = errorEstimate(h);
    if (err !== null) parts.push(`table error ≤ ${err.toExponential(1)} rad`);
    const nrays = Number(h.get('X-Symray-Rays')), nsteps = Number(h.get('X-Symray-Steps'));
    if (nrays > 0) parts.push(`${fmtCount(nrays)} rays, ${fmtCount(nsteps)} steps`);
    if (isCacheHit(h)) parts.push('from the cache');
    $('#render-info').textContent = parts.join(' · ');
  }

  /* Server-Timing: render;dur=51.8, cache;desc="miss" -> 51.8 (ms). */
  function serverTiming(h) {
    const st = h.get('Server-Timing');
    const m = st && /(?:^|,)\s*render;[^,]*dur=([0-9.eE+-]+)/.exec(st);
    return m ? Number(m[1]) : null;
  }
  /* The deflection table's error estimate (X-Table-Error, radians on the sky). */
  function errorEstimate(h) {
    const v = parseFloat(h.get('X-Table-Error'));
    return Number.isFinite(v) ? v : null;
  }
  const isCacheHit = h => /hit/i.test(h.get('X-Cache') || '');
  const fmtCount = n => (n >= 1e6 ? `${(n / 1e6).toFixed(n >= 1e7 ? 0 : 1)} M` : n >= 1e4 ? `${Math.round(n / 1e3)} k` : String(n));
  const fmtSeconds = s => (s < 1 ? `${Math.round(s * 1000)} ms` : `${s.toFixed(s < 10 ? 2 : 1)} s`);

  function describeScene(v) {
    const sky = v['sky.kind'] === 'image' ? `the stored sky “${v['sky.image']}”` : `the ${v['sky.kind']} sky`;
    return `A black hole with rg = ${v.rg} seen from r = ${v['observer.r']}, θ = ${v['observer.theta']}°, ` +
      `φ = ${v['observer.phi']}°, field of view ${v['camera.fov']}°, against ${sky}.`;
  }

  function showBusy(on, progress, text) {
    const busy = $('#busy');
    busy.hidden = !on;
    $('#viewport').setAttribute('aria-busy', on ? 'true' : 'false');
    if (!on) return;
    const bar = $('#progress');
    if (progress === null || progress === undefined) bar.removeAttribute('value');
    else bar.value = Math.max(0, Math.min(1, progress));
    if (text) $('#busy-text').textContent = text;
  }

  /* ------------------------------------------------------------ errors */

  /* The control a problem's field belongs to (forward/up: the view). */
  function fieldFor(field) {
    if (!field) return null;
    const path = DERIVED.has(field) ? 'view.yaw' : field;
    return document.querySelector(`.field[data-path="${path}"]`);
  }
  /* The field's own input or select (not its slider). */
  const controlOf = f => document.getElementById(idOf(f.dataset.path));

  function fieldError(path, text) {
    const f = fieldFor(path);
    if (!f) return false;
    f.classList.toggle('invalid', !!text);
    f.querySelector('.error').textContent = text;
    const input = controlOf(f);
    if (input) input.setAttribute('aria-invalid', text ? 'true' : 'false');
    if (text) { const adv = f.closest('details'); if (adv) adv.open = true; }
    return true;
  }

  function clearErrors() {
    for (const f of document.querySelectorAll('.field.invalid')) {
      f.classList.remove('invalid');
      f.querySelector('.error').textContent = '';
      const input = controlOf(f);
      if (input) input.setAttribute('aria-invalid', 'false');
    }
    showMessage('');
  }

  function problemText(p) {
    let text = p.detail || p.title || 'The service refused the request.';
    if (p.allowed && !text.includes(p.allowed)) text += ` Allowed: ${p.allowed}.`;
    return text;
  }

  function showProblem(p, where) {
    clearErrors();
    if (!where) { $('#view').style.transform = ''; $('#view').classList.add('stale'); }
    const text = problemText(p);
    const label = p.field && fieldFor(p.field) && fieldFor(p.field).querySelector('.name').textContent;
    const placed = fieldError(p.field, label ? `${label}: ${text}` : text);
    const prefix = where ? `${where}: ` : '';
    const what = p.title || 'Error';
    showMessage(placed ? `${prefix}${what} in “${label}” (${p.field}). ${text}` : `${prefix}${what}. ${text}`, placed && p.field);
  }

  function showMessage(text, field) {
    const m = $('#message');
    m.replaceChildren();
    m.hidden = !text;
    if (!text) return;
    m.append(text);
    if (field) {
      const go = el('button', { type: 'button', class: 'quiet small', text: 'Go to the field' });
      go.addEventListener('click', () => { const i = controlOf(fieldFor(field)); if (i) i.focus(); });
      m.append(' ', go);
    }
  }

  /* ------------------------------------------------------------ embedding */

  function updateEmbed(canonical, tooCostly) {
    const q = queryOf(values);
    const path = canonical || ('/v1/render.png' + (q ? '?' + q : ''));
    const abs = new URL(path, location.href).href;
    $('#embed-url').value = abs;
    $('#embed-open').href = abs;
    const w = values['camera.width'], h = values['camera.height'];
    const alt = 'A simulated view near a black hole (symray)';
    $('#embed-img').value = `<img src="${abs.replace(/&/g, '&amp;')}" width="${w}" height="${h}" alt="${alt}">`;
    $('#embed-curl').value = `curl -o symray.png '${abs}'`;
    const note = tooCostly ? ' This scene is over the service\'s budget for an immediate render, so an <img> of it will be refused; POST it to /v1/jobs instead.' : '';
    $('#copy-status').textContent = note;
  }

  async function copyFrom(id, button) {
    const field = document.getElementById(id);
    try {
      await navigator.clipboard.writeText(field.value);
    } catch (e) {
      field.select();
      document.execCommand && document.execCommand('copy');
    }
    const old = button.textContent;
    button.textContent = 'Copied';
    $('#copy-status').textContent = 'Copied to the clipboard.';
    setTimeout(() => { button.textContent = old; }, 1500);
  }

  /* ------------------------------------------------------------ the URL hash */

  function saveHash() {
    const parts = [];
    for (const [path, info] of params) {
      if (DERIVED.has(path)) continue;
      const t = values[path];
      if (t !== undefined && t !== '' && !isDefault(info, t)) parts.push(encodeURIComponent(path) + '=' + encodeURIComponent(t).replace(/%2C/g, ','));
    }
    const hash = parts.length ? '#' + parts.join('&') : '';
    if (hash !== location.hash) replaceHash(hash);
  }
  function replaceHash(hash) {
    try { window.history.replaceState(null, '', location.pathname + location.search + hash); } catch (e) { /* file: or sandboxed */ }
  }

  function loadHash() {
    const h = location.hash.replace(/^#/, '');
    if (!h) return false;
    const q = new URLSearchParams(h);
    let fwd = null, up = null;
    for (const [k, val] of q) {
      if (k === 'camera.forward') fwd = val.split(',').map(Number);
      else if (k === 'camera.up') up = val.split(',').map(Number);
      else if (params.has(k)) setValue(k, val);
    }
    if (fwd && fwd.length === 3 && fwd.every(Number.isFinite)) {
      const w = viewFromVectors(values, fwd, up && up.length === 3 ? up : [0, 0, 1]);
      setView({ 'view.yaw': w.yaw, 'view.pitch': w.pitch, 'view.roll': w.roll });
    }
    return true;
  }

  /* ------------------------------------------------------------ presets */

  function presetValues(name) {
    const d = {};
    for (const [p, info] of params) d[p] = info.def;
    Object.assign(d, pageDefaults());
    const fast = params.has('mode') ? { mode: 'table' } : {};
    switch (name) {
      case 'fig6':
        /* Fig. 6 of Satoh et al. (2001): a photographed sky with the hole,
         * rg = 0.5, the paper's explicit S4 at a fixed step of 0.01. The
         * paper integrated the 8-D state (frame global, traced per pixel:
         * minutes); the orbit plane gives the same rays from one deflection
         * table in a fraction of a second. The Hubble picture is not ours to
         * ship: the embedded star field (or upload a panorama). */
        return Object.assign(d, fast, { rg: '0.5', 'observer.r': '10', 'camera.fov': '60', 'sky.kind': 'stars',
          'integrator.method': 's4', 'integrator.step': 'fixed', 'integrator.tau': '0.01' });
      case 'fig9':
        /* Fig. 9: the same, against the four-colour sky of Fig. 7. */
        return Object.assign(d, fast, { rg: '0.5', 'observer.r': '10', 'camera.fov': '60', 'sky.kind': 'four-color',
          'integrator.method': 's4', 'integrator.step': 'fixed', 'integrator.tau': '0.01' });
      case 'nested': {
        /* Fig. 10: zoomed e^π toward the shadow's edge, where the sky is seen
         * again after each extra half turn; the edge sits 30 % from the left. */
        Object.assign(d, fast, { 'sky.kind': 'four-color', 'camera.samples': '2' });
        const fov = Number(d['camera.fov']) / Math.exp(Math.PI);
        d['camera.fov'] = fmt(fov, 8);
        d['view.yaw'] = fmt(shadowRadius(d) + 0.2 * fov, 12);
        return d;
      }
      default:
        return d;
    }
  }

  function pageDefaults() {
    /* Direct per-pixel tracing takes seconds a frame: a smaller image keeps
     * the page responsive when the service has no table mode. */
    const d = {};
    if (!params.has('mode')) { d['camera.width'] = '320'; d['camera.height'] = '180'; }
    else if (params.get('mode').def !== 'table') d.mode = 'table';
    return d;
  }

  function applyPreset(name) {
    pushHistory();
    const d = presetValues(name);
    for (const [p, t] of Object.entries(d)) if (t !== undefined) setValue(p, t);
    for (const b of document.querySelectorAll('[data-preset]')) b.setAttribute('aria-pressed', b.dataset.preset === name ? 'true' : 'false');
    scheduleRender(0);
  }

  /* ------------------------------------------------ looking around, zooming */

  function viewOf(v) { return { 'view.yaw': v['view.yaw'], 'view.pitch': v['view.pitch'], 'view.roll': v['view.roll'], 'camera.fov': v['camera.fov'] }; }
  function setView(o) {
    const next = Object.assign({}, values);
    for (const [k, x] of Object.entries(o)) if (x !== undefined) next[k] = x;
    for (const [k, x] of Object.entries(o)) {
      if (x === undefined) continue;
      const d = k === 'camera.fov' ? 10 : viewDigits(next);
      setValue(k, typeof x === 'number' ? fmt(k === 'view.yaw' || k === 'view.roll' ? wrap180(x) : x, d) : x);
    }
  }
  const wrap180 = a => { let x = ((a + 180) % 360 + 360) % 360 - 180; return x === -180 ? 180 : x; };
  const clampFov = f => Math.max(1e-9, Math.min(179.9, f));

  function pushHistory() {
    viewHistory.push(viewOf(values));
    if (viewHistory.length > 50) viewHistory.shift();
    $('#back').disabled = false;
  }

  function back() {
    const v = viewHistory.pop();
    if (v) setView(v);
    $('#back').disabled = viewHistory.length === 0;
    scheduleRender(0);
  }

  /* Point the view centre at image point (px, py) of the current camera. */
  function lookAtPixel(px, py, fovNew) {
    const cam = cameraOf(values);
    const d = directionAt(cam, px, py);
    const yp = yawPitchOf(d, baseFrame(values));
    setView({ 'view.yaw': yp.yaw, 'view.pitch': yp.pitch, 'camera.fov': fovNew === undefined ? undefined : clampFov(fovNew) });
  }

  /* "Next nested image": zoom by e^π about the shadow's edge on the right
   * (yaw = ψc, pitch 0), so the image of the next order lands where this
   * order's was. If the edge is out of view, go to it first. */
  function nestedNext() {
    const psi = shadowRadius(values);
    if (psi === null) return;
    pushHistory();
    const k = Math.exp(Math.PI), fov = num('camera.fov');
    const yaw = num('view.yaw'), pitch = num('view.pitch');
    const halfH = fov / 2 * num('camera.height') / num('camera.width');
    const inView = Math.abs(yaw - psi) < fov / 2 && Math.abs(pitch) < halfH;
    if (inView) setView({ 'view.yaw': psi + (yaw - psi) / k, 'view.pitch': pitch / k, 'camera.fov': clampFov(fov / k) });
    else setView({ 'view.yaw': psi + 0.2 * fov / k, 'view.pitch': 0, 'view.roll': 0, 'camera.fov': clampFov(fov / k) });
    scheduleRender(0);
  }

  /* While a new view renders, show the image on screen moved, turned and
   * scaled as the new camera would see it (exact for the centre, close
   * enough elsewhere). Only when nothing but the view changed. */
  function applyPreview() {
    const img = $('#view');
    if (!displayed) return;
    const same = [...params.keys()].every(p => DERIVED.has(p) || p === 'camera.fov' || p.startsWith('view.') ||
      String(values[p] ?? '') === String(displayed.values[p] ?? ''));
    const cD = cameraOf(displayed.values), cC = cameraOf(values);
    const fovOk = [cD.t, cC.t].every(t => Number.isFinite(t) && t > 0) && Number(values['camera.fov']) < 180;
    if (!same || !fovOk || dot(cC.f, cD.f) <= 0.05) {
      img.style.transform = '';
      img.classList.toggle('stale', true);
      return;
    }
    img.classList.remove('stale');
    const rect = img.getBoundingClientRect();
    const z = dot(cC.f, cD.f);
    const X = dot(cC.f, cD.right) / z / cD.t * rect.width / 2;
    const Y = -dot(cC.f, cD.u) / z / (cD.t * cD.H / cD.W) * rect.height / 2;
    const s = cD.t / cC.t;
    const rot = -Math.atan2(dot(cC.u, cD.right), dot(cC.u, cD.u));
    const c = Math.cos(rot), sn = Math.sin(rot);
    const tx = -(s * X * c - s * Y * sn), ty = -(s * X * sn + s * Y * c);
    const still = Math.abs(tx) < 0.01 && Math.abs(ty) < 0.01 && Math.abs(s - 1) < 1e-6 && Math.abs(rot) < 1e-6;
    img.style.transform = still ? '' : `translate(${tx}px, ${ty}px) rotate(${rot}rad) scale(${s})`;
  }

  /* Image point (in the displayed image's pixels) under a pointer event. */
  function pixelAt(e) {
    const img = $('#view');
    const r = img.getBoundingClientRect();
    const W = displayed ? displayed.W : num('camera.width'), H = displayed ? displayed.H : num('camera.height');
    return { px: (e.clientX - r.left) / r.width * W, py: (e.clientY - r.top) / r.height * H, W, H, r };
  }

  function setupPointer() {
    const vp = $('#viewport'), img = $('#view'), box = $('#zoom-box');
    let drag = null, pinch = null;
    const touches = new Map(); /* pointerId -> {x, y}: two of them pinch to zoom */
    const spread = () => { const [a, b] = [...touches.values()]; return Math.hypot(a.x - b.x, a.y - b.y); };
    vp.addEventListener('pointerdown', e => {
      if (e.button !== 0 || !displayed || e.target.closest('#busy')) return;
      touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
      if (touches.size === 2) {
        drag = null;
        pushHistory();
        pinch = { d0: spread(), t0: Math.tan(num('camera.fov') * RAD / 2) };
        vp.setPointerCapture(e.pointerId);
        return;
      }
      const boxBtn = $('#box-zoom');
      drag = { x: e.clientX, y: e.clientY, moved: false, box: e.shiftKey || boxBtn.getAttribute('aria-pressed') === 'true',
        start: Object.assign({}, values), p: pixelAt(e) };
      vp.setPointerCapture(e.pointerId);
      e.preventDefault();
    });
    vp.addEventListener('pointermove', e => {
      if (touches.has(e.pointerId)) touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
      if (pinch && touches.size === 2) {
        const k = pinch.d0 / Math.max(1, spread());
        setView({ 'camera.fov': clampFov(2 * Math.atan(pinch.t0 * k) / RAD) });
        applyPreview();
        updateEmbed();
        return;
      }
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (!drag.moved && Math.hypot(dx, dy) < 5) return;
      if (!drag.moved) { drag.moved = true; pushHistory(); }
      if (drag.box) {
        const vr = vp.getBoundingClientRect();
        Object.assign(box.style, { left: `${Math.min(e.clientX, drag.x) - vr.left}px`, top: `${Math.min(e.clientY, drag.y) - vr.top}px`,
          width: `${Math.abs(dx)}px`, height: `${Math.abs(dy)}px` });
        box.hidden = false;
        return;
      }
      /* Drag the sky: the point grabbed stays under the pointer. */
      const k = drag.p.W / drag.p.r.width;
      const saved = Object.assign({}, values);
      Object.assign(values, viewOf(drag.start));
      lookAtPixel(drag.p.W / 2 - dx * k, drag.p.H / 2 - dy * k);
      const next = viewOf(values);
      Object.assign(values, saved);
      setView(next);
      applyPreview();
      updateEmbed();
    });
    const end = e => {
      touches.delete(e.pointerId);
      if (pinch) {
        if (touches.size < 2) { pinch = null; scheduleRender(0); }
        return;
      }
      if (!drag) return;
      const d = drag;
      drag = null;
      if (!d.moved) { tracePixel(pixelAt(e)); return; }
      if (d.box) {
        box.hidden = true;
        $('#box-zoom').setAttribute('aria-pressed', 'false');
        const p = pixelAt(e);
        const bw = Math.abs(p.px - d.p.px), bh = Math.abs(p.py - d.p.py);
        if (bw > 2 && bh > 2) {
          const t = Math.tan(num('camera.fov') * RAD / 2) * Math.max(bw / p.W, bh / p.H);
          lookAtPixel((p.px + d.p.px) / 2, (p.py + d.p.py) / 2, 2 * Math.atan(t) / RAD);
        }
      }
      scheduleRender(0);
    };
    vp.addEventListener('pointerup', end);
    vp.addEventListener('pointercancel', e => { touches.delete(e.pointerId); drag = pinch = null; box.hidden = true; });

    let wheelStart = 0;
    vp.addEventListener('wheel', e => {
      if (!displayed) return;
      e.preventDefault();
      if (performance.now() - wheelStart > 800) pushHistory();
      wheelStart = performance.now();
      const p = pixelAt(e);
      const dy = e.deltaMode === 1 ? e.deltaY * 30 : e.deltaY;
      const k = Math.exp(Math.max(-1, Math.min(1, dy * 0.002)));
      const t = Math.tan(num('camera.fov') * RAD / 2);
      /* Keep the sky under the cursor where it is. */
      const cx = p.px + (p.W / 2 - p.px) * k, cy = p.py + (p.H / 2 - p.py) * k;
      lookAtPixel(cx, cy, 2 * Math.atan(t * k) / RAD);
      scheduleRender(350);
    }, { passive: false });

    img.addEventListener('keydown', e => {
      const fov = num('camera.fov'), W = num('camera.width'), H = num('camera.height');
      const step = 0.1;
      let handled = true;
      switch (e.key) {
        case 'ArrowLeft': pushHistory(); lookAtPixel(W * (0.5 - step), H / 2); break;
        case 'ArrowRight': pushHistory(); lookAtPixel(W * (0.5 + step), H / 2); break;
        case 'ArrowUp': pushHistory(); lookAtPixel(W / 2, H / 2 - W * step); break;
        case 'ArrowDown': pushHistory(); lookAtPixel(W / 2, H / 2 + W * step); break;
        case '+': case '=': pushHistory(); setView({ 'camera.fov': clampFov(2 * Math.atan(Math.tan(fov * RAD / 2) / 1.5) / RAD) }); break;
        case '-': case '_': pushHistory(); setView({ 'camera.fov': clampFov(2 * Math.atan(Math.tan(fov * RAD / 2) * 1.5) / RAD) }); break;
        case 'Enter': case ' ': tracePixel({ px: W / 2, py: H / 2, W, H }); break;
        default: handled = false;
      }
      if (handled) { e.preventDefault(); if (e.key !== 'Enter' && e.key !== ' ') scheduleRender(300); }
    });
  }

  /* ------------------------------------------------------------ tracing */

  const METHOD_COLOURS = ['#ffb000', '#4cc9f0', '#f72585', '#80ed99', '#c77dff', '#ff7b00', '#90e0ef', '#e9ff70', '#f4a261'];
  const colourOf = name => METHOD_COLOURS[Math.max(0, [...integrators.keys()].indexOf(name)) % METHOD_COLOURS.length];

  function buildTraceMethods() {
    const fs = $('#trace-methods');
    fs.querySelectorAll('label').forEach(l => l.remove());
    const names = [...integrators.keys()];
    const pick = new Set([values['integrator.method'], 's4', 'rk4', 'dopri5', 'exact'].filter(n => integrators.has(n)));
    for (const n of names) {
      const id = 'tm-' + n.replace(/[^a-zA-Z0-9]+/g, '-');
      const cb = el('input', { type: 'checkbox', id, value: n, checked: pick.has(n) });
      cb.addEventListener('change', () => lastTrace && traceAgain());
      fs.append(el('label', { for: id, class: 'chip' }, cb, el('span', { class: 'swatch', style: `background:${colourOf(n)}` }), n));
    }
  }

  function traceAgain() { if (lastTrace) tracePixel(lastTrace.p, lastTrace.values); }

  let traceCtl = null;
  async function tracePixel(p, v) {
    v = v || (displayed ? displayed.values : values);
    const W = Number(v['camera.width']), H = Number(v['camera.height']);
    const i = Math.max(0, Math.min(W - 1, Math.floor(p.px))), j = Math.max(0, Math.min(H - 1, Math.floor(p.py)));
    lastTrace = { p, values: v };
    placeMarker(i, j, W, H);
    /* Every method must integrate in the scene's frame, or the service refuses the whole trace. */
    const fits = n => { const m = integrators.get(n); return !m || !m.frames || m.frames.includes(v['integrator.frame']); };
    const methods = [...document.querySelectorAll('#trace-methods input:checked')].map(c => c.value).filter(fits);
    if (!methods.includes(v['integrator.method'])) methods.unshift(v['integrator.method']);
    const body = Object.assign(sceneJson(v), { pixel: [i, j], methods, states: 500 });
    if (traceCtl) traceCtl.abort();
    traceCtl = new AbortController();
    $('#trace-empty').hidden = true;
    $('#trace-body').hidden = false;
    $('#trace-summary').textContent = `Tracing the ray through pixel (${i}, ${j})…`;
    $('#trace-panel').setAttribute('aria-busy', 'true');
    try {
      const res = await fetch('v1/trace', { method: 'POST', headers: { 'Content-Type': 'application/json' },
        body: JSON.stringify(body), signal: traceCtl.signal });
      if (!res.ok) {
        const prob = await problemOf(res);
        $('#trace-summary').textContent = `The trace was refused: ${problemText(prob)}`;
        if (prob.field && prob.field !== 'methods' && prob.field !== 'pixel') showProblem(prob, 'Trace');
        return;
      }
      const j2 = await res.json();
      const results = Array.isArray(j2) ? j2 : (j2.results || [j2]);
      showTrace(results, i, j, v);
    } catch (e) {
      if (e.name !== 'AbortError') $('#trace-summary').textContent = `The trace failed: ${e.message}`;
    } finally {
      $('#trace-panel').setAttribute('aria-busy', 'false');
    }
  }

  function placeMarker(i, j, W, H) {
    const m = $('#marker');
    m.style.left = `${(i + 0.5) / W * 100}%`;
    m.style.top = `${(j + 0.5) / H * 100}%`;
    m.hidden = false;
  }

  const fmtNum = x => {
    if (x === null || x === undefined) return '—';
    if (typeof x !== 'number') return String(x);
    if (Number.isInteger(x)) return x.toLocaleString('en-US');
    const a = Math.abs(x);
    return a !== 0 && (a < 1e-3 || a >= 1e6) ? x.toExponential(2) : x.toPrecision(6).replace(/\.?0+$/, '');
  };

  const TRACE_ROWS = [
    ['status', 'Fate'], ['reason', 'Why it stopped'], ['sky', 'Sky point θ, φ (°)'], ['swept', 'Swept angle (°)'],
    ['order', 'Image order'], ['b', 'Impact parameter b'], ['delta', 'δ = b/b_c − 1'], ['steps', 'Steps'],
    ['evaluations', 'Evaluations'], ['iterations', 'Iterations'], ['rejected', 'Rejected steps'],
    ['h_max', 'max |H|'], ['h_final', 'final H'], ['r_min', 'Closest approach r_min'], ['error', 'Error vs exact (°)'],
    ['mode', 'Traced in mode'], ['table_error', 'Table error estimate'],
  ];

  function showTrace(results, i, j, v) {
    const ok = results.filter(r => r && !r.detail && r.status);
    const main = ok[0];
    const ref = ok.find(r => r.method === 'exact');
    const fate = main ? `${main.status}${main.reason ? ` (${main.reason})` : ''}` : 'no result';
    const order = main && main.order !== null && main.order !== undefined ? `, image order ${main.order}` : '';
    $('#trace-summary').textContent = `Pixel (${i}, ${j}): ${fate}${order}` +
      (main && main.sky ? `, reaching the sky at θ = ${fmtNum(main.sky.theta)}°, φ = ${fmtNum(main.sky.phi)}°` : '') +
      (main && main.swept !== null ? ` after sweeping ${fmtNum(main.swept)}°.` : '.');
    const thead = $('#trace-table thead'), tbody = $('#trace-table tbody');
    thead.replaceChildren(el('tr', {}, el('th', { scope: 'col', text: 'Method' }),
      ...results.map(r => el('th', { scope: 'col' }, el('span', { class: 'swatch', style: `background:${colourOf(r.method)}` }), ' ', r.method || r.title || '?'))));
    tbody.replaceChildren();
    for (const [key, label] of TRACE_ROWS) {
      const cells = results.map(r => {
        if (!r || r.detail) return key === 'status' ? (r && (r.detail || r.title)) || '—' : '';
        if (key === 'sky') return r.sky ? `${fmtNum(r.sky.theta)}, ${fmtNum(r.sky.phi)}` : '—';
        if (key === 'error') {
          if (!ref || r === ref || !r.sky || !ref.sky || !r.sky.direction || !ref.sky.direction) return '—';
          const a = unit(r.sky.direction), b = unit(ref.sky.direction);
          return fmtNum(Math.atan2(norm(cross(a, b)), dot(a, b)) / RAD); /* accurate for tiny angles, unlike acos */
        }
        return fmtNum(r[key]);
      });
      if (key === 'error' && !ref) continue;
      if ((key === 'mode' || key === 'table_error') && results.every(r => !r || r[key] === undefined || r[key] === null)) continue;
      tbody.append(el('tr', {}, el('th', { scope: 'row', text: label }), ...cells.map(c => el('td', { text: c }))));
    }
    lastResults = { ok, v };
    drawPath(ok, v);
    drawH(ok);
  }
  let lastResults = null, pathNear = false;

  function setupCanvas(c) {
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth || c.width, h = c.clientHeight || c.height;
    c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    return { g, w, h };
  }

  /* The ray in its orbit plane: x = r cos(angle), y = r sin(angle), with the
   * angle measured from the eye's radial direction (so the eye is on +x). */
  function drawPath(results, v) {
    const { g, w, h } = setupCanvas($('#path-plot'));
    const rg = Number(v.rg) || 0, r0 = Number(v['observer.r']);
    let rmax = 0;
    for (const r of results) for (const s of r.states || []) if (Number.isFinite(s.r)) rmax = Math.max(rmax, s.r);
    /* The whole ray (up to 2.2 r0), or the 4 rg around the hole where rays wind. */
    const R = pathNear && rg > 0 ? 4 * rg : 1.12 * Math.max(Math.min(rmax || r0, 2.2 * r0), r0, 3 * rg);
    const k = Math.min(w, h) / (2 * R), cx = w / 2, cy = h / 2;
    const X = x => cx + x * k, Y = y => cy - y * k;
    g.fillStyle = '#05060a'; g.fillRect(0, 0, w, h);
    g.strokeStyle = 'rgba(255,255,255,0.07)'; g.lineWidth = 1;
    const grid = niceStep(R / 3);
    for (let q = grid; q < R * 1.5; q += grid) { g.beginPath(); g.arc(cx, cy, q * k, 0, 2 * Math.PI); g.stroke(); }
    if (rg > 0) {
      g.setLineDash([4, 4]); g.strokeStyle = 'rgba(255,200,120,0.6)';
      g.beginPath(); g.arc(cx, cy, 1.5 * rg * k, 0, 2 * Math.PI); g.stroke(); g.setLineDash([]);
      g.fillStyle = '#000'; g.strokeStyle = 'rgba(255,140,60,0.9)';
      g.beginPath(); g.arc(cx, cy, Math.max(1.5, rg * k), 0, 2 * Math.PI); g.fill(); g.stroke();
    }
    g.lineWidth = 1.6;
    for (const r of results) {
      const st = (r.states || []).filter(s => Number.isFinite(s.r) && Number.isFinite(s.angle));
      if (st.length < 2) continue;
      g.strokeStyle = colourOf(r.method);
      g.beginPath();
      st.forEach((s, n) => { const a = s.angle * RAD; const x = X(s.r * Math.cos(a)), y = Y(s.r * Math.sin(a)); n ? g.lineTo(x, y) : g.moveTo(x, y); });
      g.stroke();
    }
    if (r0 < R) {
      g.fillStyle = '#fff';
      g.beginPath(); g.arc(X(r0), Y(0), 3.5, 0, 2 * Math.PI); g.fill();
      g.fillStyle = 'rgba(230,235,245,0.8)'; g.font = '12px system-ui, sans-serif';
      g.fillText('eye', X(r0) + 6, Y(0) - 6);
    }
    g.fillStyle = 'rgba(230,235,245,0.8)'; g.font = '12px system-ui, sans-serif';
    g.fillText(`rings every ${fmtNum(grid)} (rg = ${fmtNum(rg)})`, 8, h - 8);
  }

  function niceStep(x) {
    const p = 10 ** Math.floor(Math.log10(x)), m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  /* |H| on a log axis against the step number, one line per method. */
  function drawH(results) {
    const { g, w, h } = setupCanvas($('#h-plot'));
    const L = 52, Rm = 10, T = 12, B = 34;
    g.fillStyle = '#05060a'; g.fillRect(0, 0, w, h);
    const series = results.map(r => ({ m: r.method, pts: (r.states || []).filter(s => Number.isFinite(s.H) && Number.isFinite(s.step)) }))
      .filter(s => s.pts.length > 1);
    if (!series.length) { g.fillStyle = '#9aa3b5'; g.font = '13px system-ui, sans-serif'; g.fillText('No states to plot.', L, h / 2); return; }
    const floor = 1e-18;
    let smax = 1, lo = Infinity, hi = -Infinity;
    for (const s of series) for (const p of s.pts) {
      smax = Math.max(smax, p.step);
      const y = Math.log10(Math.max(floor, Math.abs(p.H)));
      lo = Math.min(lo, y); hi = Math.max(hi, y);
    }
    lo = Math.floor(lo); hi = Math.max(lo + 1, Math.ceil(hi));
    const X = s => L + s / smax * (w - L - Rm), Y = y => T + (hi - y) / (hi - lo) * (h - T - B);
    g.strokeStyle = 'rgba(255,255,255,0.08)'; g.fillStyle = '#9aa3b5'; g.font = '11px system-ui, sans-serif'; g.lineWidth = 1;
    const every = Math.ceil((hi - lo) / 8);
    for (let d = lo; d <= hi; d += every) {
      g.beginPath(); g.moveTo(L, Y(d)); g.lineTo(w - Rm, Y(d)); g.stroke();
      g.fillText(`1e${d}`, 6, Y(d) + 4);
    }
    const xs = niceStep(smax / 5);
    for (let s = 0; s <= smax; s += xs) { g.fillText(fmtNum(s), X(s) - 8, h - B + 16); }
    g.fillText('step', w - Rm - 28, h - 6);
    g.lineWidth = 1.5;
    for (const s of series) {
      g.strokeStyle = colourOf(s.m);
      g.beginPath();
      s.pts.forEach((p, n) => { const x = X(p.step), y = Y(Math.log10(Math.max(floor, Math.abs(p.H)))); n ? g.lineTo(x, y) : g.moveTo(x, y); });
      g.stroke();
    }
    let ly = T + 12;
    g.fillStyle = 'rgba(5,6,10,0.8)'; g.fillRect(w - Rm - 124, T + 1, 120, 15 * series.length + 6);
    for (const s of series) {
      g.fillStyle = colourOf(s.m); g.fillRect(w - Rm - 118, ly - 8, 10, 10);
      g.fillStyle = '#dde3ee'; g.fillText(s.m, w - Rm - 104, ly + 1); ly += 15;
    }
  }

  /* ------------------------------------------------------------ start */

  async function getJson(url) {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
    return res.json();
  }

  async function loadSkies() {
    try {
      const j = await getJson('v1/skies');
      skies = { storage: !!j.storage, stored: j.stored || [] };
    } catch (e) { skies = { storage: false, stored: [] }; }
    const input = document.getElementById(idOf('sky.image'));
    const box = $('#sky-upload-box');
    if (box) {
      box.querySelectorAll('input, button').forEach(x => { x.disabled = !skies.storage; });
      if (!skies.storage) $('#sky-upload-status').textContent = 'This server stores no skies (start it with --data-dir DIR to allow uploads).';
    }
    if (!input) return;
    const list = document.getElementById('stored-skies') || document.body.appendChild(el('datalist', { id: 'stored-skies' }));
    list.replaceChildren(...skies.stored.map(s => el('option', { value: s.name || s })));
    input.setAttribute('list', 'stored-skies');
  }

  function normaliseIntegrators(j) {
    const arr = Array.isArray(j) ? j : (j.integrators || j.methods || []);
    const map = new Map();
    for (const m of arr) {
      if (!m || !m.name) continue;
      const flags = [].concat(m.flags || [], m.kind || [], m.type || []).join(' ').toLowerCase();
      map.set(m.name, {
        adaptive: m.adaptive === true || /adaptive/.test(flags),
        implicit: m.implicit === true || /implicit/.test(flags),
        frames: Array.isArray(m.frames) ? m.frames : (typeof m.frames === 'string' ? m.frames.split(/[ ,]+/) : null),
        summary: m.summary || m.description || '',
      });
    }
    return map;
  }

  async function start() {
    let table = [];
    try {
      const doc = await getJson('openapi.json');
      table = paramsFromOpenapi(doc);
      const put = doc.paths && doc.paths['/v1/skies/{name}'] && doc.paths['/v1/skies/{name}'].put;
      const np = put && (put.parameters || []).find(x => x.name === 'name');
      if (np && np.schema && np.schema.pattern) skyNamePattern = new RegExp(np.schema.pattern);
    } catch (e) {
      showMessage(`The parameter table (/openapi.json) could not be read (${e.message}); using the built-in copy.`);
    }
    if (!table.length) table = FALLBACK_PARAMS;
    for (const p of table) {
      if (p.def === undefined) { const f = FALLBACK_PARAMS.find(x => x.path === p.path); p.def = f ? f.def : ''; }
      params.set(p.path, p);
    }
    for (const p of VIEW_PARAMS) params.set(p.path, p);
    try { integrators = normaliseIntegrators(await getJson('v1/integrators')); } catch (e) { integrators = new Map(); }
    const method = params.get('integrator.method');
    if (method && !method.choices && integrators.size) method.choices = [...integrators.keys()];
    buildControls();
    for (const [p, info] of params) setValue(p, info.def);
    for (const [p, t] of Object.entries(pageDefaults())) setValue(p, t);
    loadHash();
    buildTraceMethods();
    await loadSkies();
    for (const b of document.querySelectorAll('[data-preset]')) b.addEventListener('click', () => applyPreset(b.dataset.preset));
    for (const b of document.querySelectorAll('button.copy')) b.addEventListener('click', () => copyFrom(b.dataset.copy, b));
    $('#nested-next').addEventListener('click', nestedNext);
    $('#box-zoom').addEventListener('click', e => {
      const on = e.currentTarget.getAttribute('aria-pressed') !== 'true';
      e.currentTarget.setAttribute('aria-pressed', String(on));
    });
    $('#back').addEventListener('click', back);
    $('#reset-view').addEventListener('click', () => { pushHistory(); setView({ 'view.yaw': 0, 'view.pitch': 0, 'view.roll': 0 }); scheduleRender(0); });
    $('#cancel').addEventListener('click', () => { cancelCurrent(); showBusy(false); $('#render-info').textContent = 'Render cancelled.'; });
    $('#view').addEventListener('dragstart', e => e.preventDefault());
    $('#path-zoom').addEventListener('click', e => {
      pathNear = !pathNear;
      e.currentTarget.setAttribute('aria-pressed', String(pathNear));
      e.currentTarget.textContent = pathNear ? 'Whole ray' : 'Near the hole';
      if (lastResults) drawPath(lastResults.ok, lastResults.v);
    });
    window.addEventListener('resize', applyPreview);
    setupPointer();
    applyVisibility();
    document.body.classList.add('ready');
    scheduleRender(0);
  }

  /* For the browser test and the curious: the view math, read-only. */
  window.symray = Object.freeze({ viewVectors, viewFromVectors, cameraOf, directionAt, shadowRadius, queryOf, sceneJson, values });

  start();
})();
