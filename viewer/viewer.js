// graspmap's map page: the data the page carries (src/render/page.rs writes them), drawn
// with the vendored three.js. Everything runs from the page itself: no request leaves it.

/** The marker colour of each status that is not ok. */
const STATUS_COLORS = { collision: '#d62728', empty: '#7f7f7f', degenerate: '#9467bd', unreachable: '#ff7f0e', occluded: '#1f77b4' };

async function main() {
  const meta = JSON.parse($('meta').textContent);
  const { bytes, THREE, OrbitControls } = await loadPage();
  const get = (name) => array(bytes, meta, name);

  $('title').textContent = meta.title;
  document.title = `${meta.title} - graspmap`;
  $('cloud').textContent = `cloud: ${meta.cloud}`;
  $('source').textContent = meta.source ? `map: ${meta.source}` : '';
  $('aggregate').textContent = `${meta.aggregate}, shell ${meta.shell}; ${meta.directions} directions, ${meta.poses} poses`;

  THREE.ColorManagement.enabled = false;
  const view = $('view');
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.localClippingEnabled = true;
  renderer.setPixelRatio(window.devicePixelRatio);
  const bg = meta.background;
  renderer.setClearColor(new THREE.Color(bg[0] / 255, bg[1] / 255, bg[2] / 255));
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const com = new THREE.Vector3(...meta.com);
  const radius = meta.radius;
  const camera = new THREE.PerspectiveCamera(30, 1, radius * 0.01, radius * 100);
  camera.up.set(0, 0, 1);
  const [az, el] = meta.view.map((d) => (d * Math.PI) / 180);
  const elc = Math.max(-1.568, Math.min(1.568, el));
  const eye = new THREE.Vector3(Math.sin(az) * Math.cos(elc), -Math.cos(az) * Math.cos(elc), Math.sin(elc));
  camera.position.copy(com).addScaledVector(eye, (radius * 1.3) / Math.tan((15 * Math.PI) / 180));
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(com);
  controls.screenSpacePanning = true;
  controls.update();

  // The half-cut: the plane through the centre facing the camera.
  const cutPlane = new THREE.Plane();
  const clipping = [];
  const placeCut = () => {
    const n = camera.position.clone().sub(com).normalize();
    cutPlane.set(n.clone().negate(), n.dot(com));
  };

  // The sphere: a latitude-longitude mesh, its vertices where page.rs sampled the field.
  const { lats, lons } = meta.sphere;
  const positions = new Float32Array((lats + 1) * lons * 3);
  for (let j = 0; j <= lats; j++) {
    const lat = Math.PI / 2 - (j * Math.PI) / lats;
    for (let i = 0; i < lons; i++) {
      const lon = -Math.PI + (i * 2 * Math.PI) / lons;
      const k = (j * lons + i) * 3;
      positions[k] = com.x + radius * Math.cos(lat) * Math.cos(lon);
      positions[k + 1] = com.y + radius * Math.cos(lat) * Math.sin(lon);
      positions[k + 2] = com.z + radius * Math.sin(lat);
    }
  }
  const index = [];
  for (let j = 0; j < lats; j++) {
    for (let i = 0; i < lons; i++) {
      const a = j * lons + i;
      const b = j * lons + ((i + 1) % lons);
      index.push(a, a + lons, b, b, a + lons, b + lons);
    }
  }
  const sphereGeometry = new THREE.BufferGeometry();
  sphereGeometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const sphereColors = new THREE.BufferAttribute(new Uint8Array((lats + 1) * lons * 3), 3, true);
  sphereGeometry.setAttribute('color', sphereColors);
  sphereGeometry.setIndex(index);
  const sphereMaterial = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide, clippingPlanes: clipping });
  const sphere = new THREE.Mesh(sphereGeometry, sphereMaterial);
  scene.add(sphere);

  // The object's points.
  const pts = get('points');
  const nrm = get('normals');
  // three.js sizes attenuated points as size × (half the canvas height) / depth; a square
  // meta.point_size wide in the world needs that divided by tan(fov / 2).
  const pointSize = (meta.point_size > 0 ? meta.point_size : radius * 0.01) / Math.tan(((camera.fov / 2) * Math.PI) / 180);
  const pointGeometry = new THREE.BufferGeometry();
  pointGeometry.setAttribute('position', new THREE.BufferAttribute(pts, 3));
  const pointColors = new THREE.BufferAttribute(new Uint8Array(pts.length), 3, true);
  pointGeometry.setAttribute('color', pointColors);
  const points = new THREE.Points(pointGeometry, new THREE.PointsMaterial({ size: pointSize, vertexColors: true }));
  scene.add(points);
  // Points a completion predicted (SPEC §10) are drawn blue.
  const predicted = meta.predicted > 0 ? get('predicted') : null;
  $('pointcount').textContent =
    (meta.points < meta.points_total ? `${meta.points} of ${meta.points_total} points drawn` : `${meta.points} points`) +
    (predicted ? `, ${meta.predicted} predicted (blue)` : '');
  let zlo = Infinity;
  let zhi = -Infinity;
  for (let i = 2; i < pts.length; i += 3) {
    zlo = Math.min(zlo, pts[i]);
    zhi = Math.max(zhi, pts[i]);
  }
  const light = eye.clone().add(new THREE.Vector3(0, 0, 1)).normalize();
  const colorPoints = (how) => {
    points.visible = how !== 'hide';
    const c = pointColors.array;
    for (let i = 0; i < pts.length; i += 3) {
      if (how === 'normal') {
        for (let k = 0; k < 3; k++) c[i + k] = Math.round(((nrm[i + k] / 127 + 1) / 2) * 255);
      } else {
        // Lighter higher up, and lit from above the first view so that the shape reads.
        const t = zhi > zlo ? (pts[i + 2] - zlo) / (zhi - zlo) : 0.5;
        const lit = Math.max(0, (nrm[i] * light.x + nrm[i + 1] * light.y + nrm[i + 2] * light.z) / 127);
        const s = (0.55 + 0.45 * t) * (0.45 + 0.55 * lit);
        const seen = !predicted || predicted[i / 3] === 0;
        c[i] = (seen ? 219 : 120) * s;
        c[i + 1] = (seen ? 199 : 165) * s;
        c[i + 2] = (seen ? 168 : 230) * s;
      }
    }
    pointColors.needsUpdate = true;
  };

  // Directions, statuses, rows.
  const groupDir = get('group_dir');
  const nGroups = groupDir.length / 3;
  const poseStatus = get('pose_status');
  const poseGroup = get('pose_group');
  const rowPose = get('rows');
  const columns = meta.columns.map((c) => ({ ...c, data: get(`col:${c.name}`) }));
  const colIndex = Object.fromEntries(columns.map((c, i) => [c.name, i]));
  const cellText = (c, r) => (c.type === 'f32' ? f32text(c.data[r]) : c.type === 'int' ? String(c.data[r]) : c.texts[c.data[r]]);
  const cell = (name, r) => columns[colIndex[name]].data[r];
  const luts = Object.fromEntries(meta.colormaps.map((n) => [n, get(`lut:${n}`)]));
  const perMeasure = {};
  const measureData = (m) => {
    if (!perMeasure[m]) {
      perMeasure[m] = {
        value: get(`value:${m}`), best: get(`best:${m}`), top: get(`top:${m}`), topValue: get(`top_value:${m}`),
        field: get(`field:${m}`), valid: get(`valid:${m}`),
      };
    }
    return perMeasure[m];
  };

  const state = { measure: meta.measure, colormap: meta.colormap, group: null, row: null };

  // Markers of the poses that are not ok, one set per status, and their counts.
  const counts = new Array(meta.statuses.length).fill(0);
  for (const s of poseStatus) counts[s]++;
  const markers = {};
  meta.statuses.forEach((name, code) => {
    if (name === 'ok') return;
    const seen = new Set();
    const xyz = [];
    for (let i = 0; i < poseStatus.length; i++) {
      const g = poseGroup[i];
      if (poseStatus[i] !== code || g === 0xffffffff || seen.has(g)) continue;
      seen.add(g);
      for (let k = 0; k < 3; k++) xyz.push(meta.com[k] + groupDir[g * 3 + k] * radius * 1.015);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(xyz, 3));
    const material = new THREE.PointsMaterial({ size: 4, sizeAttenuation: false, color: new THREE.Color(STATUS_COLORS[name]), clippingPlanes: clipping });
    const p = new THREE.Points(geometry, material);
    p.visible = false;
    scene.add(p);
    markers[name] = p;
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.dataset.status = name;
    box.addEventListener('change', () => {
      p.visible = box.checked;
      requestRender();
    });
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = STATUS_COLORS[name];
    const text = document.createElement('span');
    text.className = 'count';
    text.dataset.status = name;
    text.textContent = `${name} ${counts[code]}`;
    label.append(box, swatch, text);
    $('statuses').append(label);
  });
  const okLine = document.createElement('div');
  okLine.className = 'muted count';
  okLine.dataset.status = 'ok';
  okLine.textContent = `ok ${counts[meta.statuses.indexOf('ok')]}`;
  $('statuses').prepend(okLine);

  // The gripper, the contacts and their normals at the selected pose.
  const hand = get('hand');
  const selection = new THREE.Group();
  scene.add(selection);
  const gripper = new THREE.Group();
  if (hand.length > 0) {
    const boxes = hand.length / 24;
    const faces = [];
    const edges = [];
    // A box's corner k has bit 0 for +x, bit 1 for +y, bit 2 for +z; its faces and edges
    // come from the library (the .glb's triangles, the pictures' wire frame).
    for (let b = 0; b < boxes; b++) {
      faces.push(...meta.box_triangles.flat().map((k) => 8 * b + k));
      edges.push(...meta.box_edges.flat().map((k) => 8 * b + k));
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(hand, 3));
    g.setIndex(faces);
    const e = new THREE.BufferGeometry();
    e.setAttribute('position', new THREE.BufferAttribute(hand, 3));
    e.setIndex(edges);
    gripper.add(new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: 0xb3b3b8, transparent: true, opacity: 0.55, side: THREE.DoubleSide, depthWrite: false })));
    gripper.add(new THREE.LineSegments(e, new THREE.LineBasicMaterial({ color: 0x1e1e1e })));
  }
  selection.add(gripper);
  const contacts = new THREE.Group();
  selection.add(contacts);
  selection.visible = false;

  const rowTable = $('row');
  const showRow = (r) => {
    state.row = r;
    rowTable.replaceChildren();
    if (r === null) {
      selection.visible = false;
      return;
    }
    const table = document.createElement('table');
    for (const c of columns) {
      const tr = document.createElement('tr');
      const k = document.createElement('td');
      const v = document.createElement('td');
      k.textContent = c.name;
      v.textContent = cellText(c, r);
      v.dataset.column = c.name;
      tr.append(k, v);
      table.append(tr);
    }
    rowTable.append(table);
    gripper.position.set(cell('px', r), cell('py', r), cell('pz', r));
    gripper.quaternion.set(cell('qx', r), cell('qy', r), cell('qz', r), cell('qw', r));
    contacts.clear();
    if (colIndex.status === undefined || columns[colIndex.status].texts[cell('status', r)] === 'ok') {
      for (const s of ['1', '2']) {
        const p = new THREE.Vector3(cell(`p${s}x`, r), cell(`p${s}y`, r), cell(`p${s}z`, r));
        const n = new THREE.Vector3(cell(`n${s}x`, r), cell(`n${s}y`, r), cell(`n${s}z`, r));
        const dot = new THREE.Mesh(new THREE.SphereGeometry(radius * 0.04, 12, 8), new THREE.MeshBasicMaterial({ color: 0xe8175d }));
        dot.position.copy(p);
        contacts.add(dot);
        if (n.lengthSq() > 0) contacts.add(new THREE.ArrowHelper(n.normalize(), p, radius * 0.35, 0xe8175d, radius * 0.08, radius * 0.05));
      }
      // The contacts are drawn over everything: they lie on the object's points.
      contacts.traverse((x) => {
        if (x.material) x.material.depthTest = false;
        x.renderOrder = 10;
      });
    }
    selection.visible = true;
    for (const li of $('best').children) li.classList.toggle('on', Number(li.dataset.row) === r);
    requestRender();
  };
  const selectGroup = (g) => {
    state.group = g;
    showRow(g === null ? null : measureData(state.measure).best[g]);
  };

  // The measure and the colormap: sphere colours, colour bar, best list.
  const paint = () => {
    const d = measureData(state.measure);
    const lut = luts[state.colormap];
    const c = sphereColors.array;
    for (let v = 0; v < d.field.length; v++) {
      for (let k = 0; k < 3; k++) c[v * 3 + k] = d.valid[v] ? lut[d.field[v] * 3 + k] : meta.no_data[k];
    }
    sphereColors.needsUpdate = true;
    const bar = $('barcanvas');
    const ctx = bar.getContext('2d');
    const img = ctx.createImageData(1, 256);
    for (let y = 0; y < 256; y++) {
      for (let k = 0; k < 3; k++) img.data[y * 4 + k] = lut[(255 - y) * 3 + k];
      img.data[y * 4 + 3] = 255;
    }
    ctx.putImageData(img, 0, 0);
    $('barname').textContent = state.measure;
    const list = $('best');
    list.replaceChildren();
    d.top.forEach((r, k) => {
      const li = document.createElement('li');
      li.dataset.row = r;
      li.textContent = `pose ${rowPose[r]}: ${state.measure} ${f32text(d.topValue[k])}`;
      li.addEventListener('click', () => {
        state.group = null;
        showRow(r);
      });
      list.append(li);
    });
    if (state.group !== null) selectGroup(state.group);
    requestRender();
  };
  for (const m of meta.measures) $('measure').append(new Option(m, m, m === state.measure, m === state.measure));
  for (const c of meta.colormaps) $('colormap').append(new Option(c, c, c === state.colormap, c === state.colormap));
  $('measure').addEventListener('change', (e) => {
    state.measure = e.target.value;
    paint();
  });
  $('colormap').addEventListener('change', (e) => {
    state.colormap = e.target.value;
    paint();
  });
  $('pointcolor').addEventListener('change', (e) => {
    colorPoints(e.target.value);
    requestRender();
  });
  $('cut').checked = meta.cut;
  const applyCut = () => {
    clipping.length = 0;
    if ($('cut').checked) clipping.push(cutPlane);
    sphereMaterial.needsUpdate = true;
    for (const m of Object.values(markers)) m.material.needsUpdate = true;
    requestRender();
  };
  $('cut').addEventListener('change', applyCut);

  // Hover and click: the nearest direction of the point of the sphere under the pointer.
  const raycaster = new THREE.Raycaster();
  const pointer = new THREE.Vector2();
  const directionAt = (event) => {
    const rect = renderer.domElement.getBoundingClientRect();
    pointer.set(((event.clientX - rect.left) / rect.width) * 2 - 1, -((event.clientY - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(pointer, camera);
    const hit = raycaster.intersectObject(sphere).find((h) => clipping.length === 0 || cutPlane.distanceToPoint(h.point) >= 0);
    if (!hit) return null;
    const u = hit.point.clone().sub(com).normalize();
    let best = 0;
    let bestDot = -2;
    for (let g = 0; g < nGroups; g++) {
      const dot = u.x * groupDir[g * 3] + u.y * groupDir[g * 3 + 1] + u.z * groupDir[g * 3 + 2];
      if (dot > bestDot) {
        bestDot = dot;
        best = g;
      }
    }
    return best;
  };
  renderer.domElement.addEventListener('pointermove', (event) => {
    const g = directionAt(event);
    if (g === null) {
      $('hover').textContent = '';
      return;
    }
    const v = measureData(state.measure).value[g];
    $('hover').textContent = `direction ${g}: ${state.measure} ${Number.isNaN(v) ? 'no ok pose' : f32text(v)}`;
  });
  let down = null;
  renderer.domElement.addEventListener('pointerdown', (e) => {
    down = [e.clientX, e.clientY];
  });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) selectGroup(directionAt(e));
    down = null;
  });

  // Drawing: on demand, after a change.
  let pending = false;
  const draw = () => {
    pending = false;
    placeCut();
    renderer.render(scene, camera);
  };
  function requestRender() {
    if (!pending) {
      pending = true;
      requestAnimationFrame(draw);
    }
  }
  const resize = () => {
    renderer.setSize(view.clientWidth, view.clientHeight);
    camera.aspect = view.clientWidth / Math.max(1, view.clientHeight);
    camera.updateProjectionMatrix();
    requestRender();
  };
  window.addEventListener('resize', resize);
  controls.addEventListener('change', requestRender);

  colorPoints('height');
  applyCut();
  paint();
  resize();
  draw();
  window.viewer = {
    THREE, camera, renderer, scene, meta, com, radius, f32text,
    /** The point of the sphere drawn for direction group `g`. */
    directionPoint: (g) => com.clone().addScaledVector(new THREE.Vector3(groupDir[g * 3], groupDir[g * 3 + 1], groupDir[g * 3 + 2]), radius),
    render: draw,
    firstFrameMs: performance.now(),
  };
}

main().catch((e) => {
  $('error').textContent = `The page could not start: ${e && e.message ? e.message : e}`;
  console.error(e);
});
