/* params.mjs — what the service publishes about a scene, read once at start:
 * the field table (type, range, choices, default, unit, help) from the query
 * parameters of GET /v1/render.png in /openapi.json, the sky-name pattern of
 * PUT /v1/skies/{name}, the server's limits, and the integrator registry of
 * GET /v1/integrators. Owns `params`, `integrators`, `skyNamePattern` and
 * `limits`, filled only here.
 * Must not: hold a copy of any range, default, method name or rule; touch
 * the DOM (node's test runner imports it).
 */

/* path -> {path, type ('number' | 'integer' | 'enum' | 'vec3' | 'string'),
 * unit, min, max, exclusiveMin, nullable, choices, labels (choice -> a
 * person's name, from the table), def (the text form, as a query spells
 * it), help}; page-only fields carry `page: true`. */
export const params = new Map();

/* name -> the registry's row as GET /v1/integrators serves it (summary,
 * order, explicit, implicit, symplectic, adaptive, closed_form, frames). */
export const integrators = new Map();

/* PUT /v1/skies/{name}'s pattern for a sky's name; null if it names none. */
export let skyNamePattern = null;

/* The server's limits as it runs (x-symray-limits): name -> value. */
export const limits = new Map();

/* Why a ray ends (x-symray-ray-reasons): [{code, name, text, colour}], the
 * status map's legend (its names, or on a narrow image its codes). */
export const rayReasons = [];

/* What each output's legend says it shows (x-symray-legends): output -> words. */
export const legends = new Map();

/* A field from its query parameter. The service writes one shape: `type` a
 * string or [type, "null"], numbers with minimum or a numeric
 * exclusiveMinimum and maximum, the default in its text form, and the unit
 * at the end of the description ("… Unit: deg."). */
function fieldOf(param) {
  const s = param.schema || {};
  let help = param.description || '';
  const um = /\s*Unit: ([^.]+)\.\s*/.exec(help);
  if (um) help = help.replace(um[0], ' ').trim();
  const types = [].concat(s.type);
  const type = types.find(t => t !== 'null');
  const info = { path: param.name, nullable: types.includes('null'), unit: um ? um[1] : '', help,
                 def: s.default === undefined ? '' : String(s.default), follows: s['x-symray-follows'] || null };
  if (Array.isArray(s.enum)) {
    info.type = 'enum';
    info.choices = s.enum.map(String);
    info.labels = s['x-symray-labels'] || null; /* choice -> a person's name for it */
  } else if (type === 'array') {
    info.type = 'vec3';
    info.min = s.items && s.items.minimum;
    info.max = s.items && s.items.maximum;
  } else if (type === 'integer' || type === 'number') {
    info.type = type;
    info.exclusiveMin = typeof s.exclusiveMinimum === 'number';
    info.min = info.exclusiveMin ? s.exclusiveMinimum : s.minimum;
    info.max = s.maximum;
  } else {
    info.type = 'string';
    info.max = s.maxLength;
  }
  return info;
}

/* Fills `params` from an /openapi.json document, then adds the page's own
 * fields (pageFields: rows in the same shape with `page: true`), and reads
 * the sky-name pattern. Throws if the document names no scene fields. */
export function loadParams(doc, pageFields = []) {
  params.clear();
  const paths = (doc && doc.paths) || {};
  const render = paths['/v1/render.png'] && paths['/v1/render.png'].get;
  for (const p of (render && render.parameters) || [])
    if (p.in === 'query') params.set(p.name, fieldOf(p));
  if (!params.size) throw new Error('it lists no query parameters for GET /v1/render.png');
  for (const p of pageFields) params.set(p.path, p);
  const put = paths['/v1/skies/{name}'] && paths['/v1/skies/{name}'].put;
  const name = put && (put.parameters || []).find(x => x.in === 'path' && x.name === 'name');
  skyNamePattern = name && name.schema && name.schema.pattern ? new RegExp(name.schema.pattern) : null;
  limits.clear();
  for (const l of doc['x-symray-limits'] || []) if ('value' in l) limits.set(l.name, l.value);
  rayReasons.splice(0, rayReasons.length, ...(doc['x-symray-ray-reasons'] || []));
  legends.clear();
  for (const [output, words] of Object.entries(doc['x-symray-legends'] || {})) legends.set(output, words);
}

/* Fills `integrators` from GET /v1/integrators: {"integrators": [...], "default": {...}}. */
export function loadIntegrators(doc) {
  if (!doc || !Array.isArray(doc.integrators)) throw new Error('its answer has no "integrators" list');
  integrators.clear();
  for (const m of doc.integrators) integrators.set(m.name, m);
}

/* Does method `name` integrate in `frame`? (Unknown methods: let the service say.) */
export function fitsFrame(name, frame) {
  const m = integrators.get(name);
  return !m || !Array.isArray(m.frames) || m.frames.includes(frame);
}

/* The value field `path` takes when it is not given: the rule the service
 * publishes on it (x-symray-follows: per_unit x the field it follows, e.g.
 * rg, when_zero without one, at most maximum), applied here so the field can
 * show it the moment rg changes (integrator.tau, disk.inner, disk.outer).
 * With per_unit_from {field, key} the per-unit value is the chosen row's
 * `key` (integrator.tau: the method's tau_rg in GET /v1/integrators, the
 * registry whose rows integrator.method chooses); per_unit is the default
 * row's. NaN when the service publishes no such rule for it. */
export function following(path, v) {
  const f = params.get(path) && params.get(path).follows;
  const x = f && Number(v[f.field]);
  if (!f || !(x >= 0)) return NaN;
  const row = f.per_unit_from && integrators.get(v[f.per_unit_from.field]);
  const per = row && row[f.per_unit_from.key] > 0 ? row[f.per_unit_from.key] : null;
  return x > 0 ? Math.min((per ?? f.per_unit) * x, f.maximum ?? Infinity) : per ?? f.when_zero;
}

/* Does field `p` follow field `path` (the field its rule multiplies, or the
 * one its per-unit value is chosen by)? */
export const followsField = (p, path) => {
  const f = params.get(p).follows;
  return f.field === path || (f.per_unit_from && f.per_unit_from.field === path);
};

/* Does values `v` hold field `path` at the value that follows its rule (so
 * it is not sent)? */
export function follows(path, v) {
  const want = following(path, v), t = Number(v[path]);
  return Number.isFinite(want) && Math.abs(t - want) <= 1e-9 * want;
}

/* The fields that follow another by such a rule. */
export const followers = () => [...params.values()].filter(i => i.follows).map(i => i.path);
