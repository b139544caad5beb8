// graspmap's plan page: the view's points by segment and each grasp of the plan as the
// gripper's boxes at its pose (src/render/plan_page.rs writes the data), drawn with the
// vendored three.js. A grasp clicked, in the scene or in the list, shows its plan.csv row.

async function main() {
  const meta = JSON.parse($('meta').textContent);
  const { bytes, THREE, OrbitControls } = await loadPage();
  const get = (name) => array(bytes, meta, name);

  $('title').textContent = meta.title;
  document.title = `${meta.title} - graspmap`;
  $('source').textContent = `plan: ${meta.source}`;
  $('pointcount').textContent =
    meta.points < meta.points_total ? `${meta.points} of ${meta.points_total} points drawn` : `${meta.points} points`;

  THREE.ColorManagement.enabled = false;
  const view = $('view');
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setClearColor(new THREE.Color(1, 1, 1));
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const center = new THREE.Vector3(...meta.center);
  const extent = meta.extent;
  // The view's own camera, looking at the objects, the table's up as up.
  const camera = new THREE.PerspectiveCamera(45, 1, extent * 0.01, extent * 200);
  camera.up.set(...meta.up);
  camera.position.set(...meta.camera);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  controls.screenSpacePanning = true;
  controls.update();

  // The points, each its segment's colour.
  const pointGeometry = new THREE.BufferGeometry();
  pointGeometry.setAttribute('position', new THREE.BufferAttribute(get('points'), 3));
  pointGeometry.setAttribute('color', new THREE.BufferAttribute(get('colors'), 3, true));
  const pointSize = meta.point_size / Math.tan(((camera.fov / 2) * Math.PI) / 180);
  const points = new THREE.Points(pointGeometry, new THREE.PointsMaterial({ size: pointSize, vertexColors: true }));
  scene.add(points);

  // The plan.csv rows.
  const columns = meta.columns.map((c) => ({ ...c, data: get(`col:${c.name}`) }));
  const colIndex = Object.fromEntries(columns.map((c, i) => [c.name, i]));
  const cellText = (c, r) => (c.type === 'f32' ? f32text(c.data[r]) : c.type === 'int' ? String(c.data[r]) : c.texts[c.data[r]]);
  const cell = (name, r) => columns[colIndex[name]].data[r];

  // Each grasp: its boxes (corner k has bit 0 for +x, bit 1 for +y, bit 2 for +z, as the
  // library lists them) in the gripper's frame, placed at its row's pose.
  const hands = get('hands');
  const boxes = get('boxes');
  const graspColors = get('grasp_colors');
  const grasps = [];
  let at = 0;
  for (let g = 0; g < meta.grasps; g++) {
    const n = boxes[g];
    const faces = [];
    const edges = [];
    for (let b = 0; b < n; b++) {
      faces.push(...meta.box_triangles.flat().map((k) => 8 * b + k));
      edges.push(...meta.box_edges.flat().map((k) => 8 * b + k));
    }
    const corners = hands.slice(at, at + n * 24);
    at += n * 24;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(corners, 3));
    geometry.setIndex(faces);
    const lines = new THREE.BufferGeometry();
    lines.setAttribute('position', new THREE.BufferAttribute(corners, 3));
    lines.setIndex(edges);
    const color = new THREE.Color(graspColors[g * 3] / 255, graspColors[g * 3 + 1] / 255, graspColors[g * 3 + 2] / 255);
    const mesh = new THREE.Mesh(geometry, new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.8, side: THREE.DoubleSide }));
    mesh.userData.grasp = g;
    const outline = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0x1e1e1e }));
    const group = new THREE.Group();
    group.add(mesh, outline);
    group.position.set(cell('px', g), cell('py', g), cell('pz', g));
    group.quaternion.set(cell('qx', g), cell('qy', g), cell('qz', g), cell('qw', g));
    scene.add(group);
    grasps.push({ group, mesh, outline });
  }

  const state = { grasp: null };
  const rowTable = $('row');
  const select = (g) => {
    state.grasp = g;
    rowTable.replaceChildren();
    grasps.forEach((x, k) => {
      x.outline.material.color.set(k === g ? 0xe8175d : 0x1e1e1e);
      x.group.visible = $('showall').checked || k === g;
    });
    for (const li of $('grasps').children) li.classList.toggle('on', Number(li.dataset.grasp) === g);
    if (g !== null) {
      const table = document.createElement('table');
      for (const c of columns) {
        const tr = document.createElement('tr');
        const k = document.createElement('td');
        const v = document.createElement('td');
        k.textContent = c.name;
        v.textContent = cellText(c, g);
        v.dataset.column = c.name;
        tr.append(k, v);
        table.append(tr);
      }
      rowTable.append(table);
    }
    requestRender();
  };
  for (let g = 0; g < meta.grasps; g++) {
    const li = document.createElement('li');
    li.dataset.grasp = g;
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = `rgb(${graspColors[g * 3]}, ${graspColors[g * 3 + 1]}, ${graspColors[g * 3 + 2]})`;
    const text = document.createElement('span');
    const score = colIndex[meta.measure] !== undefined ? f32text(cell(meta.measure, g)) : f32text(cell('score', g));
    text.textContent = `object ${cell('object', g)}: ${meta.measure} ${score}`;
    li.append(swatch, text);
    li.addEventListener('click', () => select(g));
    $('grasps').append(li);
  }
  if (meta.grasps === 0) $('grasps').textContent = 'no grasp';
  $('showpoints').addEventListener('change', (e) => {
    points.visible = e.target.checked;
    requestRender();
  });
  $('showall').addEventListener('change', () => select(state.grasp));

  // A click (not a drag) on a grasp's boxes selects it; elsewhere it clears the selection.
  const raycaster = new THREE.Raycaster();
  const pointer = new THREE.Vector2();
  const graspAt = (x, y) => {
    const rect = renderer.domElement.getBoundingClientRect();
    pointer.set(((x - rect.left) / rect.width) * 2 - 1, -((y - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(pointer, camera);
    const hit = raycaster.intersectObjects(grasps.filter((x) => x.group.visible).map((x) => x.mesh))[0];
    return hit ? hit.object.userData.grasp : null;
  };
  let down = null;
  renderer.domElement.addEventListener('pointerdown', (e) => {
    down = [e.clientX, e.clientY];
  });
  renderer.domElement.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) select(graspAt(e.clientX, e.clientY));
    down = null;
  });

  let pending = false;
  const draw = () => {
    pending = false;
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
  resize();
  draw();
  window.viewer = {
    THREE, camera, renderer, scene, meta, f32text, select,
    /** Where grasp `g`'s palm face centre is drawn, in the page's pixels. */
    graspPixel: (g) => {
      const p = grasps[g].group.position.clone().project(camera);
      const rect = renderer.domElement.getBoundingClientRect();
      return [rect.left + ((p.x + 1) / 2) * rect.width, rect.top + ((1 - p.y) / 2) * rect.height];
    },
    selected: () => state.grasp,
    render: draw,
  };
}

main().catch((e) => {
  $('error').textContent = `The page could not start: ${e && e.message ? e.message : e}`;
  console.error(e);
});
