// Camera AR for the virtual condition (WebXR immersive-ar): the virtual robot drawn on the real
// floor of the room, coming from the sampled bearing, where the tablet's camera looks.
//
// Offered only where the browser has immersive-ar AND can keep the page over the camera image
// (the DOM Overlays module): the Stop button must stay on screen, so a browser that cannot show
// it gets no AR, only the 2D/3D views. Plain WebGL 1, no library: one shaded-colour program and
// three meshes are all it draws, and every file is served by the robot.
//
// Frames. WebXR's `local-floor` space: y up, metres, origin on the floor. The person's frame is
// fixed at the first viewer pose of the session: the floor point under the tablet, facing where
// its camera looks (projected on the floor). A bearing b (CCW from the person's facing, as in the
// session protocol) at distance d puts the robot at  P + d (cos b · forward + sin b · left).
'use strict';

const ProxbaseAr = (() => {
  const ROBOT = { radius: 0.17, height: 0.45, parcel: 0.18, segments: 24 };  // m: a Kuri-sized base
  const COLOURS = { body: [0.69, 0.0, 0.125, 1], parcel: [0.48, 0.29, 0.0, 1], shadow: [0, 0, 0, 0.35] };
  let xr = null;  // the running session's state, or null

  async function supported() {
    if (!navigator.xr || !window.isSecureContext) return false;
    try {
      return await navigator.xr.isSessionSupported('immersive-ar');
    } catch {
      return false;
    }
  }

  // ---- 4x4 column-major matrices (the layout WebXR and WebGL use) ----
  function multiply(a, b) {
    const out = new Float32Array(16);
    for (let c = 0; c < 4; ++c) {
      for (let r = 0; r < 4; ++r) {
        let s = 0;
        for (let k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
        out[c * 4 + r] = s;
      }
    }
    return out;
  }
  function placement(x, z, yaw) {  // translation (x, 0, z) times a rotation by yaw about y
    const c = Math.cos(yaw), s = Math.sin(yaw);
    return new Float32Array([c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, x, 0, z, 1]);
  }

  // ---- meshes: interleaved position (3) + normal (3) triangles ----
  function cylinder(radius, y0, y1, n) {
    const v = [];
    for (let i = 0; i < n; ++i) {
      const a0 = (2 * Math.PI * i) / n, a1 = (2 * Math.PI * (i + 1)) / n;
      const p0 = [radius * Math.cos(a0), radius * Math.sin(a0)], p1 = [radius * Math.cos(a1), radius * Math.sin(a1)];
      const n0 = [Math.cos(a0), 0, Math.sin(a0)], n1 = [Math.cos(a1), 0, Math.sin(a1)];
      v.push(p0[0], y0, p0[1], ...n0, p1[0], y0, p1[1], ...n1, p1[0], y1, p1[1], ...n1);
      v.push(p0[0], y0, p0[1], ...n0, p1[0], y1, p1[1], ...n1, p0[0], y1, p0[1], ...n0);
      v.push(0, y1, 0, 0, 1, 0, p1[0], y1, p1[1], 0, 1, 0, p0[0], y1, p0[1], 0, 1, 0);
    }
    return new Float32Array(v);
  }
  function box(half, y0) {
    const v = [];
    const faces = [[0, 1], [0, -1], [1, 1], [1, -1], [2, 1], [2, -1]];  // axis, sign
    for (const [axis, sign] of faces) {
      const u = (axis + 1) % 3, w = (axis + 2) % 3;
      const corner = (a, b) => {
        const p = [0, 0, 0];
        p[axis] = sign * half; p[u] = a * half; p[w] = b * half;
        const nrm = [0, 0, 0];
        nrm[axis] = sign;
        return [p[0], p[1] + y0 + half, p[2], ...nrm];
      };
      const quad = sign > 0 ? [[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]]
                            : [[-1, -1], [1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]];
      for (const [a, b] of quad) v.push(...corner(a, b));
    }
    return new Float32Array(v);
  }

  const VERTEX = `
    attribute vec3 position; attribute vec3 normal;
    uniform mat4 mvp; uniform mat4 model; varying float shade;
    void main() {
      vec3 n = normalize((model * vec4(normal, 0.0)).xyz);
      shade = 0.45 + 0.55 * max(dot(n, normalize(vec3(0.3, 1.0, 0.5))), 0.0);
      gl_Position = mvp * vec4(position, 1.0);
    }`;
  const FRAGMENT = `
    precision mediump float; uniform vec4 colour; varying float shade;
    void main() { gl_FragColor = vec4(colour.rgb * shade, colour.a); }`;

  function compile(gl) {
    const shader = (type, text) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    const mesh = (data, colour) => {
      const buffer = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      return { buffer, count: data.length / 6, colour };
    };
    return {
      program: p,
      at: { position: gl.getAttribLocation(p, 'position'), normal: gl.getAttribLocation(p, 'normal') },
      un: { mvp: gl.getUniformLocation(p, 'mvp'), model: gl.getUniformLocation(p, 'model'), colour: gl.getUniformLocation(p, 'colour') },
      meshes: [
        mesh(cylinder(ROBOT.radius * 1.25, 0.002, 0.003, ROBOT.segments), COLOURS.shadow),
        mesh(cylinder(ROBOT.radius, 0.0, ROBOT.height, ROBOT.segments), COLOURS.body),
        mesh(box(ROBOT.parcel / 2, ROBOT.height), COLOURS.parcel),
      ],
    };
  }

  // The person's frame from the viewer's pose: the floor point under it, and its facing.
  function personFrame(transform) {
    const q = transform.orientation, p = transform.position;
    let fx = -2 * (q.x * q.z + q.w * q.y), fz = -(1 - 2 * (q.x * q.x + q.y * q.y));
    const len = Math.hypot(fx, fz);
    if (len < 1e-3) { fx = 0; fz = -1; } else { fx /= len; fz /= len; }  // looking straight down
    return { x: p.x, z: p.z, fx, fz };
  }

  // Where the robot stands in local-floor coordinates, and its yaw (facing the person).
  function robotPlacement(frame, d, bearingDeg) {
    const b = (bearingDeg * Math.PI) / 180;
    const lx = frame.fz, lz = -frame.fx;  // left of the facing
    const x = frame.x + d * (Math.cos(b) * frame.fx + Math.sin(b) * lx);
    const z = frame.z + d * (Math.cos(b) * frame.fz + Math.sin(b) * lz);
    return { x, z, yaw: Math.atan2(x - frame.x, z - frame.z) };
  }

  function draw(gl, scene, viewProjection, model) {
    gl.useProgram(scene.program);
    gl.uniformMatrix4fv(scene.un.mvp, false, multiply(viewProjection, model));
    gl.uniformMatrix4fv(scene.un.model, false, model);
    for (const m of scene.meshes) {
      gl.bindBuffer(gl.ARRAY_BUFFER, m.buffer);
      gl.enableVertexAttribArray(scene.at.position);
      gl.vertexAttribPointer(scene.at.position, 3, gl.FLOAT, false, 24, 0);
      gl.enableVertexAttribArray(scene.at.normal);
      gl.vertexAttribPointer(scene.at.normal, 3, gl.FLOAT, false, 24, 12);
      gl.uniform4fv(scene.un.colour, m.colour);
      gl.drawArrays(gl.TRIANGLES, 0, m.count);
    }
  }

  function onFrame(time, frame) {
    if (!xr) return;
    xr.session.requestAnimationFrame(onFrame);
    const pose = frame.getViewerPose(xr.space);
    if (!pose) return;  // tracking lost: draw nothing rather than a robot in the wrong place
    if (!xr.frame) {
      xr.frame = personFrame(pose.transform);
      xr.onChange();
    }
    const gl = xr.gl, layer = xr.session.renderState.baseLayer;
    gl.bindFramebuffer(gl.FRAMEBUFFER, layer.framebuffer);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    ++xr.frames;
    if (!xr.robot) return;
    const at = robotPlacement(xr.frame, xr.robot.d, xr.robot.bearing);
    const model = placement(at.x, at.z, at.yaw);
    for (const view of pose.views) {
      const vp = layer.getViewport(view);
      gl.viewport(vp.x, vp.y, vp.width, vp.height);
      draw(gl, xr.scene, multiply(view.projectionMatrix, view.transform.inverse.matrix), model);
    }
  }

  // Starts the camera view with `overlay` (the element holding the app and its Stop button)
  // over the camera. `onStop` is called for a tap on the camera image itself (a tap anywhere
  // stops the robot); `onEnd` when the session ends, however it ends. Throws when refused.
  async function start(overlay, { onStop, onEnd, onChange }) {
    if (xr) return;
    const session = await navigator.xr.requestSession('immersive-ar', {
      requiredFeatures: ['local-floor', 'dom-overlay'],
      domOverlay: { root: overlay },
    });
    try {
      const canvas = document.createElement('canvas');
      const gl = canvas.getContext('webgl', { xrCompatible: true, alpha: true, antialias: true });
      if (!gl) throw new Error('this tablet has no WebGL');
      await gl.makeXRCompatible();
      await session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
      const space = await session.requestReferenceSpace('local-floor');
      gl.enable(gl.DEPTH_TEST);
      gl.enable(gl.BLEND);
      gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
      xr = { session, gl, space, scene: compile(gl), frame: null, robot: null, frames: 0, onChange: onChange || (() => {}) };
    } catch (e) {
      await session.end().catch(() => {});
      throw e;
    }
    // Taps on the page over the camera are the page's (its buttons); a tap on the camera image
    // itself is a Stop, the safe reading of a touch during an approach.
    overlay.addEventListener('beforexrselect', keepPageTaps);
    session.addEventListener('select', () => onStop && onStop());
    session.addEventListener('end', () => {
      overlay.removeEventListener('beforexrselect', keepPageTaps);
      xr = null;
      if (onEnd) onEnd();
    });
    session.requestAnimationFrame(onFrame);
  }

  function keepPageTaps(e) {
    e.preventDefault();
  }

  function end() {
    if (xr) xr.session.end().catch(() => {});
  }

  // The robot at distance d (m) on the bearing (degrees, CCW from the person's facing).
  function place(d, bearingDeg) {
    if (!xr || !Number.isFinite(d) || !Number.isFinite(bearingDeg)) return;
    xr.robot = { d, bearing: bearingDeg };
    xr.onChange();
  }

  // What the camera view shows, for the status line (and anyone who cannot see it).
  function describe() {
    if (!xr) return null;
    if (!xr.frame) return 'Looking for the floor… hold the tablet toward the room.';
    if (!xr.robot) return 'The camera view is on. The robot will appear on the floor.';
    const b = xr.robot.bearing;
    const side = Math.abs(b) < 15 ? 'in front of you' : b > 0 ? 'on your left' : 'on your right';
    return `The robot is ${xr.robot.d.toFixed(1)} m from you, ${side}.`;
  }

  return { supported, start, end, place, describe, running: () => xr !== null,
           framesRendered: () => (xr ? xr.frames : 0) };
})();
