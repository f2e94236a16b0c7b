#!/usr/bin/python3
"""An independent reader of the .glb files dancerl exports, from the glTF 2.0 specification
(GLB container, accessors, node hierarchy, animation samplers), standard library only.

  glb_reader.py FILE.glb [--frame K]

Checks the GLB header and chunks, every accessor's bounds against its buffer view, and
that the animation's time input holds k / fps for k = 0..N-1 with min 0 and max (N-1)/fps.
Prints the skeleton, the frame count, fps and duration, and with --frame K the world
positions of the joints at key K, computed from the nodes' rest translations and the
animation's translation and rotation keys. Exit code 1 and one line on any problem.
"""
import json
import math
import struct
import sys

COMPONENTS = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2), 5125: ("I", 4), 5126: ("f", 4)}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class Problem(Exception):
    pass


def read_glb(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 12:
        raise Problem("shorter than the 12-byte GLB header")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67:
        raise Problem("bad magic %#x" % magic)
    if version != 2:
        raise Problem("GLB version %d" % version)
    if length != len(data):
        raise Problem("header length %d, file %d bytes" % (length, len(data)))
    chunks, offset = [], 12
    while offset < length:
        chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
        if chunk_length % 4:
            raise Problem("chunk at %d: length %d is not a multiple of 4" % (offset, chunk_length))
        chunks.append((chunk_type, data[offset + 8: offset + 8 + chunk_length]))
        offset += 8 + chunk_length
    if offset != length:
        raise Problem("chunks overrun the file")
    if not chunks or chunks[0][0] != 0x4E4F534A:
        raise Problem("the first chunk is not JSON")
    gltf = json.loads(chunks[0][1].decode("utf-8"))
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == 0x004E4942 else b""
    return gltf, binary


def accessor_values(gltf, binary, index):
    accessor = gltf["accessors"][index]
    view = gltf["bufferViews"][accessor["bufferView"]]
    fmt, size = COMPONENTS[accessor["componentType"]]
    width = WIDTH[accessor["type"]]
    start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    if start % size:
        raise Problem("accessor %d: offset %d not aligned to %d" % (index, start, size))
    count = accessor["count"]
    end = start + count * width * size
    if end > view.get("byteOffset", 0) + view["byteLength"] or end > len(binary):
        raise Problem("accessor %d: %d elements overrun its buffer view" % (index, count))
    flat = struct.unpack_from("<%d%s" % (count * width, fmt), binary, start)
    return [flat[i * width:(i + 1) * width] for i in range(count)]


def quat_rotate(q, v):
    x, y, z, w = q
    # v' = v + 2 w (q x v) + 2 q x (q x v)
    cx, cy, cz = y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (v[0] + 2 * (w * cx + ccx), v[1] + 2 * (w * cy + ccy), v[2] + 2 * (w * cz + ccz))


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def main(argv):
    path = argv[1]
    frame = int(argv[argv.index("--frame") + 1]) if "--frame" in argv else None
    gltf, binary = read_glb(path)
    if gltf["asset"]["version"] != "2.0":
        raise Problem("asset.version %s" % gltf["asset"]["version"])
    if binary and len(binary) != gltf["buffers"][0]["byteLength"]:
        raise Problem("BIN chunk %d bytes, buffers[0].byteLength %d" % (len(binary), gltf["buffers"][0]["byteLength"]))
    for i in range(len(gltf.get("accessors", []))):
        accessor_values(gltf, binary, i)
    nodes = gltf["nodes"]
    skin = gltf["skins"][0] if gltf.get("skins") else None
    joints = skin["joints"] if skin else list(range(len(nodes)))
    parent = {}
    for i, node in enumerate(nodes):
        for c in node.get("children", []):
            parent[c] = i
    names = [nodes[j]["name"] for j in joints]
    print("nodes %d" % len(nodes))
    print("joints %d %s" % (len(joints), ",".join(names)))
    print("parents %s" % ",".join(str(joints.index(parent[j])) if j in parent else "-1" for j in joints))
    if skin:
        ibm = accessor_values(gltf, binary, skin["inverseBindMatrices"])
        print("inverse_bind_matrices %d" % len(ibm))
    for mesh in gltf.get("meshes", []):
        for prim in mesh["primitives"]:
            positions = gltf["accessors"][prim["attributes"]["POSITION"]]
            indices = gltf["accessors"][prim["indices"]]
            print("mesh %s vertices %d triangles %d" % (mesh.get("name", "?"), positions["count"], indices["count"] // 3))

    animation = gltf["animations"][0]
    inputs = {s["input"] for s in animation["samplers"]}
    if len(inputs) != 1:
        raise Problem("the samplers use %d different inputs" % len(inputs))
    time_index = inputs.pop()
    time_accessor = gltf["accessors"][time_index]
    times = [t[0] for t in accessor_values(gltf, binary, time_index)]
    n = time_accessor["count"]
    fps = (n - 1) / times[-1] if n > 1 else 0.0
    fps = round(fps) if abs(fps - round(fps)) < 1e-3 else fps
    for k, t in enumerate(times):
        expected = struct.unpack("<f", struct.pack("<f", k / fps))[0]
        if t != expected:
            raise Problem("time key %d is %r, expected %r (k / %g)" % (k, t, expected, fps))
    if time_accessor["min"] != [times[0]] or time_accessor["max"] != [times[-1]] or times[0] != 0.0:
        raise Problem("time accessor min/max %s/%s, keys run %r..%r" % (time_accessor["min"], time_accessor["max"], times[0], times[-1]))
    for s in animation["samplers"]:
        if s.get("interpolation", "LINEAR") != "LINEAR":
            raise Problem("sampler interpolation %s" % s["interpolation"])
        if gltf["accessors"][s["output"]]["count"] != n:
            raise Problem("a sampler output has %d keys, the input %d" % (gltf["accessors"][s["output"]]["count"], n))
    paths = {}
    for ch in animation["channels"]:
        paths.setdefault(ch["target"]["path"], []).append(ch["target"]["node"])
    print("animation %s channels %d translation %d rotation %d" % (
        animation.get("name", "?"), len(animation["channels"]), len(paths.get("translation", [])),
        len(paths.get("rotation", []))))
    print("frames %d" % n)
    print("fps %g" % fps)
    print("time_min %.9g time_max %.9g" % (times[0], times[-1]))
    print("duration_s %.6f" % times[-1])
    if "extras" in gltf["asset"]:
        print("music %s" % gltf["asset"]["extras"].get("music", ""))

    if frame is not None:
        keys = {}
        for ch in animation["channels"]:
            sampler = animation["samplers"][ch["sampler"]]
            keys[(ch["target"]["node"], ch["target"]["path"])] = accessor_values(gltf, binary, sampler["output"])[frame]
        world_pos, world_rot = {}, {}
        for j in joints:  # parents first (SMPL order)
            t = keys.get((j, "translation"), tuple(nodes[j].get("translation", (0, 0, 0))))
            r = keys.get((j, "rotation"), tuple(nodes[j].get("rotation", (0, 0, 0, 1))))
            norm = math.sqrt(sum(c * c for c in r))
            if abs(norm - 1) > 1e-5:
                raise Problem("node %d: rotation key %d is not a unit quaternion (|q| = %g)" % (j, frame, norm))
            if j in parent:
                p = parent[j]
                moved = quat_rotate(world_rot[p], t)
                world_pos[j] = tuple(world_pos[p][i] + moved[i] for i in range(3))
                world_rot[j] = quat_mul(world_rot[p], r)
            else:
                world_pos[j], world_rot[j] = tuple(t), tuple(r)
        print("frame %d" % frame)
        for j in joints:
            print("position %s %.7f %.7f %.7f" % ((nodes[j]["name"],) + world_pos[j]))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except (Problem, KeyError, IndexError, ValueError, struct.error) as e:
        print("glb_reader: %s: %s" % (sys.argv[1] if len(sys.argv) > 1 else "?", e))
        sys.exit(1)
