// The viewer's glue: the page data (src/io/view_html.cpp) into three.js objects, the panel and the
// picking. Renders on demand (after a change), not in a loop, so a large scene idles at no cost.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('microtiles-data').textContent);
  const $ = (id) => document.getElementById(id);
  const status = $('status');

  function decode(b64, Type) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
    return new Type(bytes.buffer);
  }
  // Unsigned LEB128 values (src/io/view_html.cpp varints_base64).
  function decodeVarints(b64, count) {
    const bytes = decode(b64, Uint8Array);
    const out = new Float64Array(count);
    let p = 0;
    for (let i = 0; i < count; ++i) {
      let v = 0, scale = 1, b;
      do {
        b = bytes[p++];
        v += (b & 0x7f) * scale;
        scale *= 128;
      } while (b & 0x80);
      out[i] = v;
    }
    return out;
  }
  const rational = (text) => { const [p, q] = text.split('/'); return q === undefined ? Number(p) : Number(p) / Number(q); };
  const rgb = (c) => [c[0] / 255, c[1] / 255, c[2] / 255];
  const dim = (c) => c.map((x) => 0.25 * x + 0.75 * 235 / 255);  // as render --highlight
  const fmt = (x) => (Math.abs(x) < 1e-12 ? '0' : String(+x.toPrecision(6)));

  // ---- geometry: one non-indexed mesh (flat normals, a colour per corner) ----
  const vertices = decode(data.mesh.positions, Float32Array);
  const indices = decode(data.mesh.indices, Uint32Array);
  const triInstance = decode(data.mesh.triangleInstance, Int32Array);
  const T = triInstance.length;
  const nInst = data.instances.length;

  // ---- motions (exact text, numbers for display) and each discrete instance's F_o ----
  const rotations = data.motions.rotations.map((R) => ({ exact: R, R: R.map(rational) }));
  const rotationOf = decodeVarints(data.motions.rotationOf, data.motions.count);
  const translationText = data.motions.translations ? data.motions.translations.split(' ') : [];
  function motion(m) {
    const rot = rotations[rotationOf[m]];
    const exactT = translationText.slice(3 * m, 3 * m + 3);
    return { R: rot.R, t: exactT.map(rational), exactR: rot.exact, exactT };
  }
  const foMotions = decodeVarints(data.fo.motions, data.fo.count);
  const foImages = decodeVarints(data.fo.images, data.fo.count);
  const foStart = new Int32Array(nInst + 1);
  for (let i = 0, at = 0; i < nInst; ++i) {
    foStart[i] = at;
    at += data.instances[i].fo || 0;
    foStart[i + 1] = at;
  }
  for (let i = 0; i < nInst; ++i) {  // motion ids from their deltas (zigzag), images back to -1 = unknown
    let previous = 0;
    for (let k = foStart[i]; k < foStart[i + 1]; ++k) {
      const z = foMotions[k];
      previous += z % 2 === 0 ? z / 2 : -(z + 1) / 2;
      foMotions[k] = previous;
      foImages[k] -= 1;
    }
  }
  const motionsOf = (i) => Array.from(foMotions.subarray(foStart[i], foStart[i + 1]));
  const imagesOf = (i) => Array.from(foImages.subarray(foStart[i], foStart[i + 1]));
  const corner = new Float32Array(9 * T);
  for (let k = 0; k < 3 * T; ++k) {
    const v = indices[k];
    corner[3 * k] = vertices[3 * v];
    corner[3 * k + 1] = vertices[3 * v + 1];
    corner[3 * k + 2] = vertices[3 * v + 2];
  }
  // The triangles of each instance: triOf[start[i] .. start[i + 1]).
  const start = new Int32Array(nInst + 1);
  for (let t = 0; t < T; ++t) ++start[triInstance[t] + 1];
  for (let i = 0; i < nInst; ++i) start[i + 1] += start[i];
  const triOf = new Int32Array(T);
  {
    const fill = start.slice(0, nInst);
    for (let t = 0; t < T; ++t) triOf[fill[triInstance[t]]++] = t;
  }

  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(corner, 3));
  const colours = new Float32Array(9 * T);
  const colourAttr = new THREE.BufferAttribute(colours, 3);
  geometry.setAttribute('color', colourAttr);
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  geometry.computeBoundingBox();

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f6);
  const mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({
    vertexColors: THREE.VertexColors, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,  // lines on the surface stay visible
  }));
  scene.add(mesh);

  function segments(b64, colour) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(decode(b64, Float32Array), 3));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: colour }));
  }
  const borders = segments(data.borders, 0x505050);
  const features = segments(data.featureLines, 0x000000);
  scene.add(borders, features);

  // The triangles of instance i as their own geometry (outline and moved copy).
  function instanceGeometry(i) {
    const n = start[i + 1] - start[i];
    const p = new Float32Array(9 * n);
    for (let k = 0; k < n; ++k) p.set(corner.subarray(9 * triOf[start[i] + k], 9 * triOf[start[i] + k] + 9), 9 * k);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(p, 3));
    return g;
  }

  // ---- camera, light, controls: z up, the iso view of `microtiles render` ----
  const viewport = $('viewport');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  viewport.appendChild(renderer.domElement);
  const camera = new THREE.PerspectiveCamera(30, 1, 1e-3, 1e3);
  camera.up.set(0, 0, 1);
  scene.add(camera);
  scene.add(new THREE.AmbientLight(0xffffff, 0.5));
  const light = new THREE.DirectionalLight(0xffffff, 0.5);
  light.position.set(-2, 3, 6);  // camera space: from the upper left, mostly frontal
  camera.add(light, light.target);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.screenSpacePanning = true;

  function resetView() {
    const s = geometry.boundingSphere;
    const dist = s.radius / Math.sin(THREE.Math.degToRad(camera.fov / 2)) * 1.05;
    const eye = new THREE.Vector3(-1, -2, 1.5).normalize().multiplyScalar(dist);
    camera.near = dist / 200;
    camera.far = dist * 20;
    camera.position.copy(s.center).add(eye);
    controls.target.copy(s.center);
    camera.updateProjectionMatrix();
    controls.update();
  }

  let pending = false;
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      renderer.render(scene, camera);
    });
  }
  function resize() {
    const w = viewport.clientWidth, h = viewport.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    requestRender();
  }
  controls.addEventListener('change', requestRender);
  // Many tile borders (the castle's 20000 segments) cost software renderers more than the mesh:
  // they are left out while the camera moves and drawn again when it stops.
  const manyBorders = borders.geometry.attributes.position.count / 2 > 2000;
  let bordersWanted = true;
  controls.addEventListener('start', () => { if (manyBorders) borders.visible = false; });
  controls.addEventListener('end', () => { borders.visible = bordersWanted; requestRender(); });
  window.addEventListener('resize', resize);

  // ---- colours and highlighting ----
  const kindRgb = {
    planar: rgb(data.colours.planar), extrusion: rgb(data.colours.extrusion),
    discrete: rgb(data.colours.discrete), unassigned: rgb(data.colours.unassigned),
  };
  const palette = data.colours.instancePalette.map(rgb);
  const classRgb = data.classes.map((c) => rgb(c.rgb));
  const state = { mode: 'class', selected: -1, highlightClass: -1, motion: -1 };
  let highlighted = new Uint8Array(nInst);  // instances drawn in full colour while a class is highlighted

  function baseColour(i) {
    const inst = data.instances[i];
    if (inst.kind === 'unassigned') return kindRgb.unassigned;
    if (state.mode === 'kind') return kindRgb[inst.kind];
    if (state.mode === 'instance') return palette[inst.palette];
    return classRgb[inst.class];
  }
  function recolour() {
    const any = state.highlightClass >= 0;
    highlighted = new Uint8Array(nInst);
    const perInstance = [];
    for (let i = 0; i < nInst; ++i) {
      const keep = !any || data.instances[i].class === state.highlightClass;
      if (any && keep) highlighted[i] = 1;
      perInstance.push(keep ? baseColour(i) : dim(baseColour(i)));
    }
    for (let t = 0; t < T; ++t) {
      const c = perInstance[triInstance[t]];
      for (let k = 0; k < 3; ++k) colours.set(c, 9 * t + 3 * k);
    }
    colourAttr.needsUpdate = true;
    for (const row of document.querySelectorAll('#legend-table tbody tr')) {
      const c = data.classes[+row.dataset.cls];
      row.classList.toggle('on', c.id === state.highlightClass);
      const swatch = state.mode === 'kind' ? kindRgb[c.kind].map((x) => Math.round(255 * x)) : c.rgb;
      row.querySelector('.swatch').style.background = `rgb(${swatch.join(',')})`;
    }
    requestRender();
  }

  // ---- selection: outline of the tile, moved copy under a chosen motion ----
  let outline = null, ghost = null;
  function drop(obj) {
    if (!obj) return;
    scene.remove(obj);
    obj.traverse((o) => { if (o.geometry) o.geometry.dispose(); if (o.material) o.material.dispose(); });
  }
  function showOutline(i) {
    drop(outline);
    outline = null;
    if (i < 0) return;
    outline = new THREE.LineSegments(new THREE.EdgesGeometry(instanceGeometry(i), 1),
                                     new THREE.LineBasicMaterial({ color: 0xd01010 }));
    scene.add(outline);
  }
  function showMotion(i, m) {
    drop(ghost);
    ghost = null;
    state.motion = m;
    if (i < 0 || m < 0) return requestRender();
    const { R, t } = motion(m);
    const M = new THREE.Matrix4().set(R[0], R[1], R[2], t[0], R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2], 0, 0, 0, 1);
    const g = instanceGeometry(i);
    ghost = new THREE.Group();
    ghost.add(new THREE.Mesh(g, new THREE.MeshBasicMaterial({
      color: 0xff0080, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthTest: false })));
    ghost.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 1),
                                     new THREE.LineBasicMaterial({ color: 0xa00050, depthTest: false })));
    ghost.renderOrder = 1;
    ghost.matrixAutoUpdate = false;
    ghost.matrix.copy(M);
    ghost.updateMatrixWorld(true);
    scene.add(ghost);
    requestRender();
  }

  function kindCount(kind) {
    let c = 0, n = 0;
    for (const k of data.classes) if (k.kind === kind) ++c, n += k.instances.length;
    return [c, n];
  }

  function select(i) {
    state.selected = i;
    state.highlightClass = i >= 0 ? data.instances[i].class : -1;
    showOutline(i);
    showMotion(-1, -1);
    recolour();
    const panel = $('selection');
    panel.hidden = i < 0;
    if (i < 0) return;
    const inst = data.instances[i];
    const cls = data.classes[inst.class];
    $('sel-instance').textContent = String(i);
    $('sel-class').textContent = String(inst.class);
    $('sel-kind').textContent = inst.kind;
    $('sel-area').textContent = fmt(inst.area);
    const discrete = inst.kind === 'discrete';
    $('sel-fo').textContent = discrete ? String(inst.fo) : '∞ (a continuous family)';
    $('sel-g').textContent = cls.group ? String(cls.group.selfOrder) + (cls.group.consistent ? '' : ' (inconsistent images)')
                                       : discrete ? '?' : '— (slippable class)';
    $('sel-highlighted').textContent = `${cls.instances.length} instance${cls.instances.length === 1 ? '' : 's'} of class ${inst.class}`;
    const note = $('slippable-note');
    note.hidden = discrete;
    if (inst.kind === 'planar') note.textContent = 'F_o is infinite: the tile slides and turns in its plane.';
    else if (inst.kind === 'extrusion')
      note.textContent = 'F_o is infinite: the tile slides along its direction (' + inst.direction.map(fmt).join(', ') + ').';
    else note.textContent = 'a voxel tile without a class.';
    const list = $('motion-list');
    list.innerHTML = '';
    $('motion-text').textContent = '';
    $('motions').hidden = !discrete;
    if (!discrete) return;
    const images = imagesOf(i);
    motionsOf(i).forEach((m, k) => {
      const o = document.createElement('option');
      o.value = String(k);
      const image = images[k];
      o.textContent = `T${m} → instance ${image < 0 ? '?' : image}${m === 0 ? ' (identity)' : ''}`;
      list.appendChild(o);
    });
  }
  $('motion-list').addEventListener('change', (e) => {
    const k = +e.target.value;
    const m = motionsOf(state.selected)[k], image = imagesOf(state.selected)[k], mo = motion(m);
    const row = (r) => mo.exactR.slice(3 * r, 3 * r + 3).join('  ');
    $('motion-text').textContent = `T${m}: x ↦ R x + t\nR = [ ${row(0)} ]\n    [ ${row(1)} ]\n    [ ${row(2)} ]\n` +
                                   `t = ( ${mo.exactT.join(', ')} )\ncarries instance ${state.selected} onto ` +
                                   (image < 0 ? 'an unrecorded instance' : `instance ${image}`);
    showMotion(state.selected, m);
  });

  // ---- picking: a click is a press and release without a drag ----
  const raycaster = new THREE.Raycaster();
  function ndcOf(clientX, clientY) {
    const r = renderer.domElement.getBoundingClientRect();
    return new THREE.Vector2((clientX - r.left) / r.width * 2 - 1, -((clientY - r.top) / r.height) * 2 + 1);
  }
  function pickNdc(ndc) {
    raycaster.setFromCamera(ndc, camera);
    const hit = raycaster.intersectObject(mesh, false)[0];
    return hit ? triInstance[hit.faceIndex] : -1;
  }
  let down = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { down = e.button === 0 ? [e.clientX, e.clientY] : null; });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
    down = null;
    select(pickNdc(ndcOf(e.clientX, e.clientY)));
  });
  window.addEventListener('keydown', (e) => { if (e.key === 'Escape') select(-1); });

  // ---- panel: summary, controls, legend ----
  const name = data.input ? data.input.split('/').pop() : 'decomposition';
  document.title = 'microtiles: ' + name;
  $('title').textContent = name;
  $('summary').textContent = [`r = ${data.r}`, data.method, `${nInst} instances`, `${data.classes.length} classes`,
                              `${T} triangles`, data.complete ? 'complete' : 'INCOMPLETE'].join(' · ');
  if (data.featureNote) {
    $('feature-note').hidden = false;
    $('feature-note').textContent = data.featureNote;
  }
  $('kind-counts').textContent = ['planar', 'extrusion', 'discrete', 'unassigned']
    .map((k) => [k, kindCount(k)]).filter(([, c]) => c[0] > 0)
    .map(([k, c]) => `${k}: ${c[0]} class${c[0] === 1 ? '' : 'es'}, ${c[1]} instances`).join(' · ');
  const tbody = document.querySelector('#legend-table tbody');
  for (const c of data.classes) {
    const tr = document.createElement('tr');
    tr.dataset.cls = String(c.id);
    tr.innerHTML = '<td><span class="swatch"></span></td>' +
                   `<td>${c.id}</td><td>${c.kind}</td><td>${c.instances.length}</td>`;
    tr.addEventListener('click', () => {
      select(-1);
      state.highlightClass = state.highlightClass === c.id ? -1 : c.id;
      recolour();
    });
    tbody.appendChild(tr);
  }
  $('colour-mode').addEventListener('change', (e) => { state.mode = e.target.value; recolour(); });
  $('show-features').addEventListener('change', (e) => { features.visible = e.target.checked; requestRender(); });
  $('show-borders').addEventListener('change', (e) => { borders.visible = bordersWanted = e.target.checked; requestRender(); });
  $('reset-view').addEventListener('click', resetView);

  // ---- a small interface for tests and scripts ----
  function boxOfInstance(i) {
    const b = new THREE.Box3();
    const p = new THREE.Vector3();
    for (let k = start[i]; k < start[i + 1]; ++k)
      for (let c = 0; c < 3; ++c) b.expandByPoint(p.fromArray(corner, 9 * triOf[k] + 3 * c));
    return b;
  }
  const boxJson = (b) => ({ min: b.min.toArray(), max: b.max.toArray() });
  window.microtilesView = {
    ready: false,
    loadMs: 0,
    triangles: T,
    // A point of the instance that the camera sees (its own triangle is the first hit there), in
    // the page's CSS pixels for a mouse click; null when no triangle centre of it is visible.
    screenPositionOfInstance(i) {
      const r = renderer.domElement.getBoundingClientRect();
      const p = new THREE.Vector3();
      for (let k = start[i]; k < start[i + 1]; ++k) {
        p.set(0, 0, 0);
        for (let c = 0; c < 3; ++c) p.add(new THREE.Vector3().fromArray(corner, 9 * triOf[k] + 3 * c));
        p.divideScalar(3).project(camera);
        if (Math.abs(p.x) > 0.98 || Math.abs(p.y) > 0.98 || p.z > 1) continue;
        if (pickNdc(new THREE.Vector2(p.x, p.y)) !== i) continue;
        return { x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height };
      }
      return null;
    },
    highlightedInstances() { const out = []; highlighted.forEach((h, i) => { if (h) out.push(i); }); return out; },
    selectedInstance() { return state.selected; },
    instanceBox(i) { return boxJson(boxOfInstance(i)); },
    movedCopyBox() { return ghost ? boxJson(new THREE.Box3().setFromObject(ghost.children[0])) : null; },
  };

  resize();
  resetView();
  recolour();
  requestAnimationFrame(() => {
    renderer.render(scene, camera);
    status.hidden = true;
    window.microtilesView.loadMs = performance.now();
    window.microtilesView.ready = true;
  });
})();
