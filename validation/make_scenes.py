"""The validation scenes: Mitsuba 3 XML scenes with OBJ meshes that both renderers read.

    python3 validation/make_scenes.py            # writes validation/scenes/<name>/

Every scene is built here in code, in metres with y up, as closed or nearly closed rooms
of one-sided, flat-shaded diffuse surfaces lit by area emitters, and written as

    validation/scenes/<name>/scene.xml           # camera, materials, emitters, shapes
    validation/scenes/<name>/<material>.obj      # one mesh file per material

`radiosity render validation/scenes/<name>/scene.xml` reads the same file that
Mitsuba's `mi.load_file` reads, so both see the same geometry, reflectances and
radiance. Meshes are flat shaded in Mitsuba too (`face_normals`), since radiosity's
elements are flat. Boxes are closed (their bottoms lie on the floor, back to back with
it), as models from modelling tools are.

The scenes (what each one tests):

* `cornell`: Mitsuba's own Cornell box (`mi.cornell_box()`, exported from its dictionary
  by bench/mitsuba/mitsuba_scene.py); a light 1 cm below the ceiling, blocks on the floor.
* `two_rooms`: two rooms joined by a doorway in a thick wall; the light is in the first,
  the camera in the second, which is lit only through the doorway. Boxes and a
  tessellated sphere stand on the floors; the dividing wall stands on the floor and meets
  the ceiling and the outer walls.
* `cove`: a room lit only by a cove: an upward emitter on a ledge along one wall behind a
  baffle, so that every visible surface is lit by light that bounced off the ceiling;
  walls, ledge and baffle lie centimetres from the emitter. A table with thin legs, a
  column and steps.
* `contacts`: objects resting on the floor, on each other and standing against walls (a
  cabinet in a corner, a shelf board on a wall, stacked boxes), lit by two ceiling panels.
* `thin_walls`: a room divided by a thin two-sided partition with a window and a door
  opening, and a slab wall 1 cm thick; the light on one side.
* `curved`: tessellated spheres resting on the floor (point contacts), a cylinder standing
  on it, a torus lying on it and a cone, under a ceiling light.
* `interior`: `builtin:interior:1`, the furnished room, written by
  `radiosity inspect --write-obj` (see validation/README.md).
* `office` (held out): an office with a desk, a monitor, shelves against a wall and two
  ceiling panels hung 2 cm below the ceiling.
* `corridor` (held out): an L-shaped corridor lit by a skylight at its far end, seen
  around the corner.

The held-out scenes were written before any tuning and their figures looked at only
at the end: no default was chosen on them.
"""

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# Reflectances (linear RGB) and emitted radiances, W/(m² sr).
WHITE = (0.75, 0.75, 0.75)
GREY = (0.5, 0.5, 0.5)
FLOOR = (0.45, 0.38, 0.30)
WOOD = (0.50, 0.33, 0.18)
RED = (0.63, 0.08, 0.06)
GREEN = (0.14, 0.45, 0.09)
BLUE = (0.10, 0.20, 0.55)
STONE = (0.60, 0.58, 0.52)
DARK = (0.12, 0.12, 0.12)


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class Scene:
    """Faces grouped by material; emitters are materials with a radiance."""

    def __init__(self, name):
        self.name = name
        self.materials = {}  # name -> (reflectance, radiance or None, two_sided)
        self.faces = {}  # material -> list of polygons (lists of points)
        self.camera = None

    def material(self, name, reflectance, radiance=None, two_sided=False):
        self.materials[name] = (reflectance, radiance, two_sided)
        self.faces.setdefault(name, [])

    def poly(self, mat, pts):
        self.faces[mat].append([tuple(float(c) for c in p) for p in pts])

    def quad(self, mat, o, u, v):
        """The parallelogram o, o+u, o+u+v, o+v; its front faces along u × v."""
        self.poly(mat, [o, add(o, u), add(add(o, u), v), add(o, v)])

    def box(self, mat, lo, hi, skip=()):
        """An axis-aligned box with outward faces; `skip` names faces left out
        ('-x', '+x', '-y', '+y', '-z', '+z')."""
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        dx, dy, dz = (x1 - x0, 0, 0), (0, y1 - y0, 0), (0, 0, z1 - z0)
        faces = {
            "-x": ((x0, y0, z0), dz, dy),
            "+x": ((x1, y0, z0), dy, dz),
            "-y": ((x0, y0, z0), dx, dz),
            "+y": ((x0, y1, z0), dz, dx),
            "-z": ((x0, y0, z0), dy, dx),
            "+z": ((x0, y0, z1), dx, dy),
        }
        for k, (o, u, v) in faces.items():
            if k not in skip:
                self.quad(mat, o, u, v)

    def room(self, mat_walls, mat_floor, mat_ceiling, size, skip=()):
        """The inside of [0, size]: six quads facing inwards."""
        x, y, z = size
        faces = {
            "floor": (mat_floor, (0, 0, 0), (0, 0, z), (x, 0, 0)),
            "ceiling": (mat_ceiling, (0, y, 0), (x, 0, 0), (0, 0, z)),
            "-x": (mat_walls, (0, 0, 0), (0, y, 0), (0, 0, z)),
            "+x": (mat_walls, (x, 0, 0), (0, 0, z), (0, y, 0)),
            "-z": (mat_walls, (0, 0, 0), (x, 0, 0), (0, y, 0)),
            "+z": (mat_walls, (0, 0, z), (0, y, 0), (x, 0, 0)),
        }
        for k, (m, o, u, v) in faces.items():
            if k not in skip:
                self.quad(m, o, u, v)

    def light(self, mat, centre, half_x, half_z, facing_down=True):
        """A horizontal emitter centred at `centre`, facing down (or up)."""
        cx, cy, cz = centre
        o = (cx - half_x, cy, cz - half_z)
        u, v = (2 * half_x, 0, 0), (0, 0, 2 * half_z)
        if facing_down:
            self.quad(mat, o, u, v)  # X × Z = -Y
        else:
            self.quad(mat, o, v, u)

    def sphere(self, mat, centre, r, slices=24, stacks=12):
        """A UV sphere (flat triangles at the poles, quads between), outward."""
        def p(i, j):
            th = math.pi * j / stacks
            ph = 2 * math.pi * i / slices
            return add(centre, (r * math.sin(th) * math.cos(ph), -r * math.cos(th), r * math.sin(th) * math.sin(ph)))

        for j in range(stacks):
            for i in range(slices):
                a, b = p(i, j), p(i + 1, j)
                c, d = p(i + 1, j + 1), p(i, j + 1)
                if j == 0:
                    self.poly(mat, [a, d, c])
                elif j == stacks - 1:
                    self.poly(mat, [a, d, b])
                else:
                    self.poly(mat, [a, d, c, b])

    def cylinder(self, mat, base, r, h, n=32, bottom=True, top=True):
        def p(i, y):
            ph = 2 * math.pi * i / n
            return (base[0] + r * math.cos(ph), base[1] + y, base[2] + r * math.sin(ph))

        for i in range(n):
            self.poly(mat, [p(i, 0), p(i, h), p(i + 1, h), p(i + 1, 0)])
        if top:
            self.poly(mat, [p(i, h) for i in range(n, 0, -1)])
        if bottom:
            self.poly(mat, [p(i, 0) for i in range(n)])

    def cone(self, mat, base, r, h, n=32):
        apex = (base[0], base[1] + h, base[2])

        def p(i):
            ph = 2 * math.pi * i / n
            return (base[0] + r * math.cos(ph), base[1], base[2] + r * math.sin(ph))

        for i in range(n):
            self.poly(mat, [p(i), apex, p(i + 1)])
        self.poly(mat, [p(i) for i in range(n)])

    def torus(self, mat, centre, big, small, n=32, m=12):
        """A torus lying flat (axis y), resting on y = centre.y - small."""
        def p(i, j):
            u = 2 * math.pi * i / n
            v = 2 * math.pi * j / m
            rr = big + small * math.cos(v)
            return (centre[0] + rr * math.cos(u), centre[1] + small * math.sin(v), centre[2] + rr * math.sin(u))

        for i in range(n):
            for j in range(m):
                self.poly(mat, [p(i, j), p(i, j + 1), p(i + 1, j + 1), p(i + 1, j)])

    def table(self, mat, x0, z0, w, d, h, leg=0.04, top=0.03):
        self.box(mat, (x0, h - top, z0), (x0 + w, h, z0 + d))
        for lx, lz in ((x0, z0), (x0 + w - leg, z0), (x0, z0 + d - leg), (x0 + w - leg, z0 + d - leg)):
            self.box(mat, (lx, 0, lz), (lx + leg, h - top, lz + leg))

    def look(self, origin, target, fov, up=(0, 1, 0)):
        self.camera = (origin, target, up, fov)

    def write(self, folder):
        os.makedirs(folder, exist_ok=True)
        for name in os.listdir(folder):
            if name.endswith(".obj"):
                os.remove(os.path.join(folder, name))
        out = ['<scene version="3.0.0">',
               '  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>']
        o, t, up, fov = self.camera
        f3 = lambda v: ", ".join(repr(float(c)) for c in v)
        out.append(
            '  <sensor type="perspective" id="camera">\n'
            '    <string name="fov_axis" value="x"/>\n'
            f'    <float name="fov" value="{fov!r}"/>\n'
            f'    <transform name="to_world"><lookat origin="{f3(o)}" target="{f3(t)}" up="{f3(up)}"/></transform>\n'
            '    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="128"/>'
            '<rfilter type="box"/></film>\n'
            "  </sensor>")
        for m, (refl, rad, two) in self.materials.items():
            if not self.faces[m]:
                continue
            bsdf = f'<bsdf type="diffuse"><rgb name="reflectance" value="{f3(refl)}"/></bsdf>'
            if two:
                bsdf = f'<bsdf type="twosided">{bsdf}</bsdf>'
            em = "" if rad is None else f'<emitter type="area"><rgb name="radiance" value="{f3(rad)}"/></emitter>'
            out.append(f'  <shape type="obj" id="{m}"><string name="filename" value="{m}.obj"/>'
                       f'<boolean name="face_normals" value="true"/>{bsdf}{em}</shape>')
            write_obj(os.path.join(folder, f"{m}.obj"), self.faces[m])
        out.append("</scene>")
        with open(os.path.join(folder, "scene.xml"), "w") as f:
            f.write("\n".join(out) + "\n")


def write_obj(path, polys):
    index = {}
    verts = []
    lines = []
    for poly in polys:
        ids = []
        for p in poly:
            if p not in index:
                index[p] = len(verts) + 1
                verts.append(p)
            ids.append(index[p])
        lines.append("f " + " ".join(str(i) for i in ids))
    with open(path, "w") as f:
        for v in verts:
            f.write("v %r %r %r\n" % v)
        f.write("\n".join(lines) + "\n")


def two_rooms():
    s = Scene("two_rooms")
    s.material("walls", WHITE)
    s.material("floor", FLOOR)
    s.material("boxes", GREY)
    s.material("red", RED)
    s.material("sphere", BLUE)
    s.material("light", WHITE, radiance=(30.0, 28.0, 24.0))
    W, H, D, T = 4.0, 2.6, 4.0, 0.15  # room width (x), height, depth (z); wall thickness
    X = 2 * W + T
    s.room("walls", "floor", "walls", (X, H, D))
    # The dividing wall: a slab from x = W to W + T standing on the floor and meeting the
    # ceiling and both outer walls, with a doorway of 0.9 m × 2.1 m at z = 2.6..3.5.
    d0, d1, dh = 2.6, 3.5, 2.1
    for xw, sgn in ((W, -1), (W + T, 1)):
        # Face towards room A (x = W, facing -x) or B (x = W + T, facing +x).
        parts = [((0, 0), (d0, H)), ((d1, 0), (D, H)), ((d0, dh), (d1, H))]
        for (za, ya), (zb, yb) in parts:
            o = (xw, ya, za)
            u, v = (0, 0, zb - za), (0, yb - ya, 0)
            if sgn < 0:
                s.quad("walls", o, u, v)
            else:
                s.quad("walls", o, v, u)
    # Door jambs and lintel (facing into the doorway).
    s.quad("walls", (W, 0, d0), (T, 0, 0), (0, dh, 0))  # faces +z
    s.quad("walls", (W, 0, d1), (0, dh, 0), (T, 0, 0))  # faces -z
    s.quad("walls", (W, dh, d0), (T, 0, 0), (0, 0, d1 - d0))  # faces -y
    # Room A: the light, a box and a red box against the back wall.
    s.light("light", (1.6, H - 0.01, 2.0), 0.3, 0.3)
    s.box("boxes", (0.8, 0, 0.7), (1.6, 0.6, 1.5))
    s.box("red", (2.6, 0, 0.0), (3.4, 1.0, 0.5))
    # Room B: boxes on the floor, one against the far wall, and a sphere on the floor.
    s.box("boxes", (W + T + 1.2, 0, 1.0), (W + T + 1.9, 0.7, 1.7))
    s.box("red", (X - 0.6, 0, 0.8), (X, 1.2, 1.6))
    s.sphere("sphere", (W + T + 1.0, 0.35, 2.9), 0.35, 24, 12)
    s.look((X - 0.3, 1.5, 0.3), (W - 0.4, 0.9, 3.2), 75.0)
    return s


def cove():
    s = Scene("cove")
    s.material("walls", WHITE)
    s.material("ceiling", (0.8, 0.8, 0.8))
    s.material("floor", FLOOR)
    s.material("wood", WOOD)
    s.material("stone", STONE)
    s.material("light", WHITE, radiance=(40.0, 36.0, 30.0))
    W, H, D = 5.0, 3.0, 4.0
    s.room("walls", "floor", "ceiling", (W, H, D))
    # The ledge: a box 0.3 m deep along the wall x = 0 at 2.40..2.45 m, wall to wall.
    ly0, ly1, depth = 2.40, 2.45, 0.30
    s.box("walls", (0.0, ly0, 0.0), (depth, ly1, D))
    # The emitter: an upward strip 0.1 m wide, 5 mm above the ledge, 4 cm from the wall.
    s.light("light", (0.09, ly1 + 0.005, D / 2), 0.05, D / 2 - 0.05, facing_down=False)
    # The baffle: a slab 2 cm thick, 0.25 m tall, at the ledge's front edge.
    s.box("walls", (depth - 0.02, ly1, 0.0), (depth, ly1 + 0.25, D))
    # Table with thin legs, a column, and steps against the far wall.
    s.table("wood", 2.2, 1.6, 1.2, 0.8, 0.75, leg=0.035)
    s.box("stone", (3.4, 0, 0.5), (3.8, H, 0.9))
    for k in range(3):
        s.box("stone", (1.0 + 0.3 * k, 0, 0.0), (1.3 + 0.3 * k, 0.18 * (k + 1), 0.9))
    s.look((4.8, 1.5, 3.8), (1.0, 1.2, 0.6), 80.0)
    return s


def contacts():
    s = Scene("contacts")
    s.material("walls", WHITE)
    s.material("floor", FLOOR)
    s.material("grey", GREY)
    s.material("red", RED)
    s.material("green", GREEN)
    s.material("wood", WOOD)
    s.material("light", WHITE, radiance=(18.0, 18.0, 18.0))
    W, H, D = 4.0, 2.5, 4.0
    s.room("walls", "floor", "walls", (W, H, D))
    s.light("light", (1.3, H - 0.01, 2.0), 0.35, 0.35)
    s.light("light", (2.9, H - 0.01, 2.0), 0.35, 0.35)
    s.box("grey", (1.0, 0, 1.2), (1.7, 0.5, 1.9))  # on the floor
    s.box("red", (1.15, 0.5, 1.35), (1.55, 0.8, 1.75))  # stacked on it
    s.box("green", (2.2, 0, 0.0), (3.2, 0.9, 0.45))  # against the back wall
    s.box("wood", (0.0, 0, 0.0), (0.6, 1.8, 0.6))  # a cabinet in the corner
    s.box("wood", (W - 0.3, 1.2, 1.0), (W, 1.23, 2.6))  # a shelf board on the wall
    s.box("grey", (W - 0.25, 1.23, 1.2), (W, 1.5, 1.5))  # a box on the shelf, at the wall
    s.box("green", (2.6, 0, 2.4), (3.0, 0.4, 2.8))
    s.look((3.4, 1.7, 3.8), (1.6, 0.6, 0.8), 70.0)
    return s


def thin_walls():
    s = Scene("thin_walls")
    s.material("walls", WHITE)
    s.material("floor", FLOOR)
    s.material("partition", (0.7, 0.68, 0.6), two_sided=True)
    s.material("grey", GREY)
    s.material("light", WHITE, radiance=(25.0, 25.0, 25.0))
    W, H, D = 6.0, 2.5, 4.0
    s.room("walls", "floor", "walls", (W, H, D))
    # A zero-thickness two-sided partition at x = 3 with a window (z 0.8..1.8, y 1.0..1.8)
    # and a door (z 2.8..3.6, y 0..2.0), as rectangles around the openings.
    x = 3.0
    zs = [0.0, 0.8, 1.8, 2.8, 3.6, D]
    rects = [
        ((0.0, 0.0), (0.8, H)),
        ((0.8, 0.0), (1.8, 1.0)),
        ((0.8, 1.8), (1.8, H)),
        ((1.8, 0.0), (2.8, H)),
        ((2.8, 2.0), (3.6, H)),
        ((3.6, 0.0), (D, H)),
    ]
    del zs
    for (za, ya), (zb, yb) in rects:
        s.quad("partition", (x, ya, za), (0, 0, zb - za), (0, yb - ya, 0))
    # A slab wall 1 cm thick on the right, standing out from the back wall, 1.2 m long.
    s.box("walls", (4.5, 0, 0.0), (4.51, H, 1.2))
    s.box("grey", (4.9, 0, 1.8), (5.5, 0.8, 2.4))
    s.light("light", (1.5, H - 0.01, 2.0), 0.4, 0.4)
    s.look((5.8, 1.6, 3.8), (2.0, 1.0, 1.2), 75.0)
    return s


def curved():
    s = Scene("curved")
    s.material("walls", WHITE)
    s.material("floor", FLOOR)
    s.material("blue", BLUE)
    s.material("red", RED)
    s.material("stone", STONE)
    s.material("green", GREEN)
    s.material("light", WHITE, radiance=(20.0, 20.0, 20.0))
    W, H, D = 4.0, 2.6, 4.0
    s.room("walls", "floor", "walls", (W, H, D))
    s.light("light", (2.0, H - 0.01, 2.0), 0.4, 0.4)
    s.sphere("blue", (1.2, 0.4, 1.4), 0.4, 32, 16)
    s.sphere("red", (2.0, 0.2, 2.6), 0.2, 24, 12)
    s.cylinder("stone", (2.9, 0, 1.2), 0.25, 1.4, 32)
    s.torus("green", (1.3, 0.1, 2.9), 0.35, 0.1, 32, 12)
    s.cone("red", (3.2, 0, 2.8), 0.3, 0.7, 32)
    s.look((3.6, 1.8, 3.8), (1.8, 0.3, 1.6), 65.0)
    return s


def office():
    s = Scene("office")
    s.material("walls", (0.78, 0.76, 0.72))
    s.material("floor", (0.30, 0.30, 0.32))
    s.material("ceiling", (0.82, 0.82, 0.82))
    s.material("desk", WOOD)
    s.material("dark", DARK)
    s.material("shelf", (0.6, 0.55, 0.45))
    s.material("books", RED)
    s.material("light", WHITE, radiance=(22.0, 22.0, 21.0))
    W, H, D = 4.5, 2.8, 3.6
    s.room("walls", "floor", "ceiling", (W, H, D))
    for cx in (1.4, 3.1):
        s.light("light", (cx, H - 0.02, 1.8), 0.3, 0.6)
    # Desk against the back wall, a monitor on it, a chair-like block in front.
    s.box("desk", (1.2, 0.72, 0.0), (2.8, 0.75, 0.8))
    s.box("desk", (1.2, 0.0, 0.0), (1.25, 0.72, 0.8))
    s.box("desk", (2.75, 0.0, 0.0), (2.8, 0.72, 0.8))
    s.box("dark", (1.7, 0.75, 0.15), (2.3, 1.15, 0.18))
    s.box("dark", (1.95, 0.75, 0.18), (2.05, 0.78, 0.3))
    s.box("dark", (1.75, 0.0, 1.1), (2.25, 0.45, 1.6))
    # Shelves against the wall x = W.
    for k, y in enumerate((0.4, 0.9, 1.4, 1.9)):
        s.box("shelf", (W - 0.35, y, 0.8), (W, y + 0.03, 2.4))
        s.box("books", (W - 0.3, y + 0.03, 0.9 + 0.2 * k), (W, y + 0.3, 1.3 + 0.2 * k))
    s.box("shelf", (W - 0.35, 0.0, 0.78), (W, 2.2, 0.8))
    s.box("shelf", (W - 0.35, 0.0, 2.4), (W, 2.2, 2.42))
    s.look((0.4, 1.6, 3.4), (2.6, 0.8, 0.6), 72.0)
    return s


def corridor():
    s = Scene("corridor")
    s.material("walls", (0.7, 0.7, 0.7))
    s.material("floor", (0.35, 0.32, 0.3))
    s.material("door", WOOD)
    s.material("light", WHITE, radiance=(12.0, 13.0, 15.0))
    H = 2.5
    # L-shaped corridor, 1.6 m wide: leg A along +z from (0..1.6, 0..8); leg B along +x
    # from x = 1.6 to 7 at z 6.4..8. Built as floor/ceiling polygons and wall quads.
    floor = [(0, 0, 0), (0, 0, 8), (7, 0, 8), (7, 0, 6.4), (1.6, 0, 6.4), (1.6, 0, 0)]
    # Floor and ceiling as two rectangles each (the L is not convex).
    s.quad("floor", (0, 0, 0), (0, 0, 6.4), (1.6, 0, 0))
    s.quad("floor", (0, 0, 6.4), (0, 0, 1.6), (7, 0, 0))
    s.quad("walls", (0, H, 0), (1.6, 0, 0), (0, 0, 6.4))
    s.quad("walls", (0, H, 6.4), (7, 0, 0), (0, 0, 1.6))
    ring = floor + [floor[0]]
    for a, b in zip(ring, ring[1:]):
        # The wall along the outline from a to b, facing inwards.
        s.poly("walls", [a, (a[0], H, a[2]), (b[0], H, b[2]), b])
    # A skylight over the far end of leg B, facing down.
    s.light("light", (6.3, H - 0.01, 7.2), 0.5, 0.6)
    # Doors set into the walls (slabs 3 cm proud) and a bench against a wall.
    s.box("door", (0.0, 0.0, 2.0), (0.03, 2.0, 2.9))
    s.box("door", (1.57, 0.0, 4.0), (1.6, 2.0, 4.9))
    s.box("door", (3.5, 0.0, 7.97), (4.4, 2.0, 8.0))
    s.box("door", (1.2, 0.0, 0.5), (1.6, 0.45, 1.8))
    s.look((0.8, 1.6, 0.2), (1.2, 1.2, 7.0), 70.0)
    return s


SCENES = {
    "two_rooms": two_rooms,
    "cove": cove,
    "contacts": contacts,
    "thin_walls": thin_walls,
    "curved": curved,
    "office": office,
    "corridor": corridor,
}


def main():
    names = sys.argv[1:] or list(SCENES)
    for n in names:
        if n == "cornell":
            sys.path.insert(0, os.path.join(HERE, "..", "bench", "mitsuba"))
            import mitsuba_scene as ms

            mi = ms.setup()
            d = ms.scene_dict(mi)
            d["sensor"]["film"]["width"] = 128
            d["sensor"]["film"]["height"] = 128
            folder = os.path.join(HERE, "scenes", "cornell")
            os.makedirs(folder, exist_ok=True)
            with open(os.path.join(folder, "scene.xml"), "w") as f:
                # The integrator and the box filter of the dictionary, which to_xml does
                # not write (Mitsuba's default filter is a Gaussian).
                xml = (
                    ms.to_xml(mi, d)
                    .replace(
                        '<scene version="3.0.0">',
                        '<scene version="3.0.0">\n  <integrator type="path"><integer name="max_depth" value="-1"/></integrator>',
                    )
                    .replace("</film>", '<rfilter type="box"/></film>')
                )
                f.write(xml)
            continue
        SCENES[n]().write(os.path.join(HERE, "scenes", n))
        print("wrote", n)


if __name__ == "__main__":
    main()
