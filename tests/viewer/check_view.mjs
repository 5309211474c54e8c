// The viewer in a real browser (issue 27 part 3): Debian's chromium, headless, driven by
// playwright-core (this folder's package-lock.json; no browser download).
//   node check_view.mjs CLI SOURCE_DIR OUT_DIR   the ctest viewer_browser
//   node check_view.mjs --time PAGE.html [PNG]     load time and a click on a big page (castle)
// Exits 77 (ctest: skipped) when chromium or playwright-core is missing.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const SKIP = 77;
// MICROTILES_CHROMIUM: another chromium binary (the only one tried when set).
const candidates = process.env.MICROTILES_CHROMIUM ? [process.env.MICROTILES_CHROMIUM] : ['/usr/bin/chromium'];
const chromiumPath = candidates.find((p) => existsSync(p));
if (!chromiumPath) {
  console.log(`skipped: no chromium at ${candidates[0]} (apt-get install chromium, or run scripts/setup.sh)`);
  process.exit(SKIP);
}
let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch {
  console.log('skipped: playwright-core is not installed (npm ci in tests/viewer, or run scripts/setup.sh)');
  process.exit(SKIP);
}

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) ++failures;
}

const browser = await chromium.launch({ executablePath: chromiumPath });
const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });

// Opens a page and waits for its first frame; returns [page, milliseconds from navigation].
async function open(file) {
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  const t0 = Date.now();
  await page.goto(pathToFileURL(file).href);
  await page.waitForFunction(() => window.microtilesView && window.microtilesView.ready, null, { timeout: 120000 });
  const ms = Date.now() - t0;
  check(errors.length === 0, `${path.basename(file)}: no script errors${errors.length ? ': ' + errors.join('; ') : ''}`);
  return [page, ms];
}

// Pixels of the screenshot by colour, decoded by the browser (an <img> on a canvas), not by the viewer.
async function colourCounts(png) {
  const page = await context.newPage();
  const counts = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const px = g.getImageData(0, 0, c.width, c.height).data;
    let grey = 0, yellow = 0;
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i], gr = px[i + 1], b = px[i + 2];
      // Planar grey (160,160,160) and extrusion yellow (230,200,40), both under Lambert shading.
      if (Math.max(r, gr, b) - Math.min(r, gr, b) <= 4 && r >= 70 && r <= 215) ++grey;
      if (r >= 90 && Math.abs(gr / r - 200 / 230) < 0.05 && b / r < 0.3) ++yellow;
    }
    return { grey, yellow, total: px.length / 4 };
  }, png.toString('base64'));
  await page.close();
  return counts;
}

async function screenshot(page, file) {
  const png = await page.screenshot({ path: file });
  console.log(`     screenshot ${file}`);
  return png;
}

const text = (page, id) => page.$eval('#' + id, (e) => e.textContent.trim());

if (process.argv[2] === '--time') {
  const file = path.resolve(process.argv[3]);
  const [page, ms] = await open(file);
  const loadMs = await page.evaluate(() => window.microtilesView.loadMs);
  const triangles = await page.evaluate(() => window.microtilesView.triangles);
  console.log(`${file}: ${(readFileSync(file).length / 1e6).toFixed(2)} MB, ${triangles} triangles, ` +
              `first frame ${ms} ms after navigation (${Math.round(loadMs)} ms in the page)`);
  // Interactive: a click selects within a frame or two, an orbit drag redraws.
  const canvas = await page.$('canvas');
  const box = await canvas.boundingBox();
  let t0 = Date.now();
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  console.log(`click at the centre: instance ${await page.evaluate(() => window.microtilesView.selectedInstance())}` +
              ` selected and drawn in ${Date.now() - t0} ms`);
  t0 = Date.now();
  await page.mouse.move(box.x + 300, box.y + 300);
  await page.mouse.down();
  for (let k = 1; k <= 20; ++k) await page.mouse.move(box.x + 300 + 10 * k, box.y + 300);
  await page.mouse.up();
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  console.log(`orbit drag of 20 steps: ${Date.now() - t0} ms`);
  if (process.argv[4]) await screenshot(page, process.argv[4]);
  await browser.close();
  process.exit(0);
}

const [cli, source, out] = process.argv.slice(2);
mkdirSync(out, { recursive: true });
const run = (...args) => execFileSync(cli, args, { stdio: ['ignore', 'ignore', 'inherit'] });

// The box (unit cube [0.5, 2]^3 at r = 1/4: planar face interiors, extrusion edge strips, 8 corner
// tiles with |F_o| = 24 and |G_tau| = 3) through decompose --view; the keep through view.
const cubeDir = path.join(out, 'cube'), keepDir = path.join(out, 'keep');
// --fo-lists: the check of a motion below reads the corner's F_o list and images.
run('decompose', path.join(source, 'tests/data/cube_quads.off'), '--r', '1/4', '-o', cubeDir, '--view', '--fo-lists');
run('decompose', path.join(source, 'data/keep.off'), '--r', '1/4', '-o', keepDir);
run('view', keepDir, '-o', path.join(out, 'keep-view.html'));
run('view', cubeDir, '-o', path.join(out, 'cube-view.html'));
check(readFileSync(path.join(cubeDir, 'view.html')).equals(readFileSync(path.join(out, 'cube-view.html'))),
      'decompose --view and view DIR write the same page');

for (const [name, file] of [['cube', path.join(cubeDir, 'view.html')], ['keep', path.join(out, 'keep-view.html')]]) {
  const [page, ms] = await open(file);
  console.log(`     ${name}: ${readFileSync(file).length} bytes, first frame after ${ms} ms`);
  const c = await colourCounts(await screenshot(page, path.join(out, `${name}.png`)));
  check(c.grey > 0.005 * c.total, `${name}: planar grey drawn (${c.grey} of ${c.total} pixels)`);
  check(c.yellow > 0.002 * c.total, `${name}: extrusion yellow drawn (${c.yellow} pixels)`);
  if (name === 'keep') {
    await page.close();
    continue;
  }

  // Click a corner tile where the camera sees it, with the mouse.
  const json = JSON.parse(readFileSync(path.join(cubeDir, 'decomposition.json'), 'utf8'));
  const corners = json.classes.find((k) => k.kind === 'discrete');
  check(corners && corners.instances.length === 8, 'the cube has a discrete class of 8 corner tiles');
  let target = -1, at = null;
  for (const id of corners.instances) {
    at = await page.evaluate((i) => window.microtilesView.screenPositionOfInstance(i), id);
    if (at) { target = id; break; }
  }
  check(target >= 0, `a corner tile is visible (instance ${target} at ${JSON.stringify(at)})`);
  await page.mouse.click(at.x, at.y);
  await page.waitForSelector('#selection:not([hidden])');
  check(await text(page, 'sel-instance') === String(target), `panel: instance ${await text(page, 'sel-instance')}`);
  check(await text(page, 'sel-class') === String(corners.id), `panel: class ${await text(page, 'sel-class')}`);
  check(await text(page, 'sel-kind') === 'discrete', `panel: kind ${await text(page, 'sel-kind')}`);
  check(await text(page, 'sel-fo') === '24', `panel: |F_o| = ${await text(page, 'sel-fo')}`);
  check(await text(page, 'sel-g') === '3', `panel: |G_tau| = ${await text(page, 'sel-g')}`);
  check(Number(await text(page, 'sel-area')) === 0.1875, `panel: area ${await text(page, 'sel-area')} (3 squares of 1/16)`);
  const lit = await page.evaluate(() => window.microtilesView.highlightedInstances());
  check(lit.length === 8 && lit.every((i) => corners.instances.includes(i)),
        `8 instances highlighted, the class's (${lit.join(',')})`);
  await screenshot(page, path.join(out, 'cube-selected.png'));

  // A motion of F_o that carries the tile onto another corner: the moved copy lies on that corner.
  const inst = json.instances[target];
  const k = inst.images.findIndex((im) => im !== target);
  await page.selectOption('#motion-list', String(k));
  const moved = await page.evaluate(() => window.microtilesView.movedCopyBox());
  const image = await page.evaluate((i) => window.microtilesView.instanceBox(i), inst.images[k]);
  const near = (a, b) => a.every((x, j) => Math.abs(x - b[j]) < 1e-5);
  check(moved && near(moved.min, image.min) && near(moved.max, image.max),
        `motion T${inst.transforms[k]} draws the tile on instance ${inst.images[k]} (${JSON.stringify(moved)})`);
  check((await text(page, 'motion-text')).includes(`onto instance ${inst.images[k]}`), 'panel names the image');
  await screenshot(page, path.join(out, 'cube-motion.png'));
  await page.close();
}

await browser.close();
console.log(failures === 0 ? 'viewer: all checks passed' : `viewer: ${failures} check(s) failed`);
process.exit(failures === 0 ? 0 : 1);
