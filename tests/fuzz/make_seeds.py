#!/usr/bin/env python3
"""make_seeds.py — writes the seed corpora in tests/fuzz/corpus/ (scene JSON,
scenes to trace, query strings, PNG files, HTTP request heads). A maintainer's tool: the files it writes are
committed, so neither CI nor the fuzz run needs Python. Standard library only.
Usage: python3 tests/fuzz/make_seeds.py   (from anywhere; overwrites seeds)"""
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write(kind, name, data):
    path = os.path.join(HERE, "corpus", kind, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# ------------------------------------------------------------- scene JSON
FULL = ('{"camera":{"forward":null,"fov":60,"height":36,"samples":1,"up":[0,0,1],"width":64},'
        '"integrator":{"frame":"planar","iteration_tolerance":1e-14,"max_iterations":50,'
        '"max_steps":100000,"method":"yoshida6-grouped","step":"hybrid","tau":0.04,"tolerance":1e-09},'
        '"mode":"table","observer":{"phi":0,"r":20,"theta":90},"output":"image","rg":1,'
        '"sky":{"image":"","kind":"grid","radius":null},"table_tolerance":1e-09}')
SCENES = {
    "ok-empty.json": "{}",
    "ok-full.json": FULL,
    "ok-global-direct.json": '{"integrator":{"method":"rk4","frame":"global","step":"fixed","tau":0.01},'
                             '"mode":"direct","camera":{"forward":[0,1,-0.2],"up":[0,0,1],"fov":90},'
                             '"sky":{"kind":"image","image":"milky-way_2.png","radius":1000}}',
    "ok-adaptive-order.json": '{"rg":0,"observer":{"r":1e9,"theta":0,"phi":-360},'
                              '"integrator":{"method":"dopri5","tolerance":0.1},"output":"order",'
                              '"camera":{"width":16384,"height":1,"samples":16}}',
    "ok-edge-numbers.json": '{"observer":{"phi":-0.0,"theta":4.9e-324},"camera":{"width":5.0,'
                            '"up":[1e-320,0,0]},"sky":{"radius":1e12},"table_tolerance":1e-13}',
    "ok-gl4.json": '{"integrator":{"method":"gl4","iteration_tolerance":1e-16,"max_iterations":1000},'
                   '"sky":{"kind":"four-color"},"camera":{"fov":179.9}}',
    "bad-truncated.json": '{"camera":{"fov":',
    "bad-unknown-field.json": '{"camera":{"zoom":2}}',
    "bad-nan.json": '{"camera":{"fov":NaN}}',
    "bad-duplicate-key.json": '{"rg":1,"rg":2}',
    "bad-deep-nesting.json": "[" * 4000 + "]" * 4000,
    "bad-deep-object.json": '{"camera":' * 300 + "{}" + "}" * 300,
    "bad-wrong-type.json": '{"camera":"wide"}',
    "bad-short-vector.json": '{"camera":{"up":[0,0]}}',
    "bad-range.json": '{"camera":{"width":100000,"height":-1}}',
    "bad-pixels.json": '{"camera":{"width":16384,"height":16384}}',
    "bad-traversal.json": '{"sky":{"kind":"image","image":"../../etc/passwd"}}',
    "bad-utf8-key.json": b'{"\xff\xfe":1}',
    "bad-utf8-value.json": b'{"sky":{"image":"a\xc0\xafb"}}',
    "bad-nul.json": '{"sky":{"image":"a\\u0000b"}}',
    "bad-huge-exponent.json": '{"rg":1e999}',
    "bad-huge-integer.json": '{"camera":{"width":123456789012345678901234567890}}',
    "bad-inside-horizon.json": '{"rg":2,"observer":{"r":1}}',
    "bad-not-object.json": "[1,2,3]",
    "bad-string-number.json": '{"camera":{"fov":"30"}}',
    "bad-trailing.json": '{} {}',
    "bad-dotted-key.json": '{"camera.fov":30}',
    "bad-null-fov.json": '{"camera":{"fov":null}}',
    "bad-unknown-method.json": '{"integrator":{"method":"euler"}}',
}

# Scenes for the trace target: accepted ones at the edges of the ranges.
TRACES = {name: text for name, text in SCENES.items() if name.startswith("ok-")}
TRACES.update({
    "ok-rk4-large-tau.json": '{"integrator":{"method":"rk4","tau":4}}',
    "ok-exact.json": '{"integrator":{"method":"exact"},"observer":{"r":3.0000001}}',
    "ok-near-horizon.json": '{"observer":{"r":1.000001},"sky":{"radius":1.5}}',
    "ok-flat.json": '{"rg":0,"observer":{"r":1e-9},"camera":{"fov":0.001}}',
    "ok-pole-global.json": '{"integrator":{"frame":"global","method":"s4","step":"fixed"},'
                           '"observer":{"theta":0},"camera":{"forward":[0,0,-1],"up":[0,0,1]}}',
    "ok-dopri5-loose.json": '{"integrator":{"method":"dopri5","tolerance":0.1,"tau":100}}',
    "ok-gl4-one-iteration.json": '{"integrator":{"method":"gl4","max_iterations":1,"tau":50}}',
    "ok-s2-far.json": '{"integrator":{"method":"s2","max_steps":1},"observer":{"r":1e9},"sky":{"radius":1e12}}',
})

# ---------------------------------------------------------- query strings
QUERIES = {
    "ok-size": "camera.fov=30&camera.width=64&camera.height=36",
    "ok-sky": "sky.kind=grid&sky.radius=inf&mode=direct&output=order",
    "ok-vectors": "camera.forward=0,1,0&camera.up=%5B0,0,1%5D",
    "ok-global": "camera.forward=null&integrator.method=rk4&integrator.frame=global&integrator.step=fixed",
    "ok-image": "sky.kind=image&sky.image=milky-way",
    "ok-blanks": "camera.fov=+%2030%20&observer.r=1e2&rg=-0",
    "ok-limits": "rg=0&observer.r=1e9&sky.radius=1e12&integrator.max_steps=100000000",
    "bad-no-value": "camera.fov",
    "bad-not-number": "camera.fov=abc",
    "bad-escape": "%zz=1",
    "bad-overflow": "camera.width=1e999",
    "bad-traversal": "sky.kind=image&sky.image=..%2F..%2Fetc%2Fpasswd",
    "bad-inside": "observer.r=0.5",
    "bad-nan": "camera.fov=nan",
    "bad-nul": "camera.fov=30%00junk",
    "bad-hex": "camera.fov=0x1e",
    "bad-vector": "camera.up=1,2",
    "bad-utf8": "sky.image=%C3%A9toiles",
    "bad-unknown": "zoom=2&camera.fov=30",
}

# --------------------------------------------------- HTTP request heads
# fuzz_http's budget is 4096 bytes (each header line counting 80 more).
GET = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"
JSON_POST = ("POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nContent-Type: application/json\r\n"
             "Content-Length: 33\r\n\r\n{\"camera\":{\"width\":8,\"height\":8}}")
HELLO = bytes.fromhex("16030100a5010000a10303" + "11" * 32 + "000020c02bc02fc02cc030cca9cca8c013c014009c009d002f0035000a01000058"
                      "0000000e000c0000096c6f63616c686f7374")
HTTP = {
    "ok-get-healthz": GET,
    "ok-post-render": JSON_POST,
    "ok-chunked": "POST /v1/trace HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n",
    "ok-render-query": "GET /v1/render.png?camera.fov=30&camera.width=64&camera.height=36&sky.kind=four-color"
                       "&camera.forward=0,1,0&sky.radius=inf&observer.r=1e2 HTTP/1.1\r\nHost: x\r\n\r\n",
    "ok-absolute-form": "GET http://x:8080/v1/render.png?camera.fov=+30%20 HTTP/1.1\r\nHost: y\r\n\r\n",
    "ok-options-star": "OPTIONS * HTTP/1.1\r\nHost: x\r\n\r\n",
    "ok-http10": "GET /v1/skies/milky-way HTTP/1.0\r\n\r\n",
    "ok-forwarded": "GET /v1/jobs/abc HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 1.2.3.4, 203.0.113.7\r\n"
                    "x-forwarded-for: 10.0.0.1\r\n\r\n",
    "ok-forwarded-v6": "DELETE /v1/skies/a HTTP/1.1\r\nHost: [::1]:8080\r\nX-Forwarded-For: 2001:db8::1, ::1\r\n\r\n",
    "ok-headers": "PUT /v1/skies/sky_1 HTTP/1.1\r\nHost: x\r\nContent-Type: image/png\r\nX-Empty:\r\n"
                  "X-Tab: a\tb\r\nX-Obs: \xe9\r\nContent-Length: 0\r\n\r\n",
    "ok-pipelined": GET + GET,
    "ok-query-repeated": "GET /v1/estimate?camera.width=64&camera.width=-1 HTTP/1.1\r\nHost: x\r\n\r\n",
    "ok-query-range": "GET /v1/render.png?camera.fov=500&camera.zoom=2 HTTP/1.1\r\nHost: x\r\n\r\n",
    "ok-query-no-value": "GET /v1/render.png?camera.fov&%zz=1&sky.image=a%00b HTTP/1.1\r\nHost: x\r\n\r\n",
    "ok-static": "HEAD /%2e%2e/etc/passwd HTTP/1.1\r\nHost: x\r\n\r\n",
    "bad-two-content-lengths": "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\nContent-Length: 33\r\n\r\n",
    "bad-content-length-minus": "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Length: -1\r\n\r\n",
    "bad-content-length-list": "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Length: 33, 33\r\n\r\n",
    "bad-content-length-hex": "POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Length: 0x21\r\n\r\n",
    "bad-te-identity": "POST /v1/render HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: identity\r\nContent-Length: 2\r\n\r\n{}",
    "bad-te-and-cl": "POST /v1/render HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nContent-Length: 2\r\n\r\n",
    "bad-te-http10": "POST /v1/render HTTP/1.0\r\nTransfer-Encoding: chunked\r\n\r\n",
    "bad-nul-target": "GET /index.html\0.png HTTP/1.1\r\nHost: x\r\n\r\n",
    "bad-escape-target": "GET /v1/render.png?camera.fov=30\x1b[31m HTTP/1.1\r\nHost: x\r\n\r\n",
    "bad-fragment": "GET /#top HTTP/1.1\r\nHost: x\r\n\r\n",
    "bad-nul-first": "\0\r\n\r\n",
    "bad-tls-client-hello": HELLO,
    "bad-ssh-banner": "SSH-2.0-OpenSSH_9.2p1 Debian-2\r\n",
    "bad-http2-preface": "PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n",
    "bad-two-hosts": "GET /healthz HTTP/1.1\r\nHost: x\r\nHost: y\r\n\r\n",
    "bad-no-host": "GET /healthz HTTP/1.1\r\n\r\n",
    "bad-host-userinfo": "GET /healthz HTTP/1.1\r\nHost: u@x\r\n\r\n",
    "bad-authority-percent": "GET http://x%2fv1/healthz HTTP/1.1\r\nHost: x\r\n\r\n",
    "bad-bare-lf": "GET /healthz HTTP/1.1\nHost: x\n\n",
    "bad-obs-fold": "GET /healthz HTTP/1.1\r\nHost: x\r\nX-a: b\r\n c\r\n\r\n",
    "bad-space-before-colon": "GET /healthz HTTP/1.1\r\nHost : x\r\n\r\n",
    "bad-header-too-large": "GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + "a" * 5000 + "\r\n\r\n",
    "bad-many-headers": "GET /healthz HTTP/1.1\r\nHost: x\r\n" + "X: v\r\n" * 60 + "\r\n",
    "bad-line-too-long": "GET /v1/render.png?camera.fov=" + "1" * 5000 + " HTTP/1.1\r\nHost: x\r\n\r\n",
    "incomplete-trickle": "GET /healthz HTTP/1.1\r\nHost: x\r\nX-a: b\r\n",
}

# -------------------------------------------------------------------- PNG


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png(width, height, depth, colour, rows, interlace=0, extra=b"", idat=None):
    """rows: raw scanlines, each with its filter byte already in front."""
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, interlace)
    data = idat if idat is not None else zlib.compress(b"".join(rows), 9)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + extra + chunk(b"IDAT", data) + chunk(b"IEND", b"")


rgb8 = png(2, 2, 8, 2, [b"\x00" + bytes([255, 0, 0, 0, 255, 0]), b"\x00" + bytes([0, 0, 255, 255, 255, 255])])
rgba16 = png(3, 2, 16, 6, [b"\x00" + struct.pack(">12H", 65535, 0, 0, 65535, 0, 65535, 0, 32768,
                                                        0, 0, 65535, 0),
                           b"\x01" + bytes(24)])
gray1 = png(4, 4, 1, 0, [b"\x00\xa0", b"\x00\x50", b"\x00\xf0", b"\x00\x00"])
palette = png(2, 2, 8, 3, [b"\x00\x00\x01", b"\x00\x01\x00"],
              extra=chunk(b"PLTE", bytes([10, 20, 30, 200, 100, 50])) + chunk(b"tRNS", b"\x80"))
# Adam7 of a 5x5 grey+alpha image: the passes' scanlines, filter 0 each
passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]
raw = b""
for x0, y0, dx, dy in passes:
    cols = len(range(x0, 5, dx))
    for _ in range(y0, 5, dy):
        if cols:
            raw += b"\x00" + bytes([77, 200] * cols)
interlaced = png(5, 5, 8, 4, None, interlace=1, idat=zlib.compress(raw, 9))
bomb = png(100000, 100000, 8, 2, None, idat=zlib.compress(b"\x00" * 1024, 9))
wide = png(300, 10, 8, 2, None, idat=zlib.compress(b"\x00" * 64, 9))
# fuzz_png's limits are 64 px per side and 2048 px
at_pixel_limit = png(64, 32, 8, 2, [b"\x02" + bytes(range(192))] * 32)
over_pixels = png(64, 64, 8, 2, [b"\x00" + bytes(192)] * 64)
PNGS = {
    "ok-rgb8.png": rgb8,
    "ok-rgba16.png": rgba16,
    "ok-gray1.png": gray1,
    "ok-palette-trns.png": palette,
    "ok-interlaced-ga8.png": interlaced,
    "ok-64x32-at-pixel-limit.png": at_pixel_limit,
    "bad-64x64-over-pixel-limit.png": over_pixels,
    "bad-bomb-100000x100000.png": bomb,
    "bad-wide-300x10.png": wide,
    "bad-truncated.png": rgb8[: len(rgb8) - 20],
    "bad-short-idat.png": png(8, 8, 8, 2, None, idat=zlib.compress(b"\x00" * 30, 9)),
    "bad-bad-crc.png": rgb8[:29] + b"\x00\x00\x00\x00" + rgb8[33:],
    "bad-signature-only.png": b"\x89PNG\r\n\x1a\n",
    "bad-not-png.gif": b"GIF89a\x01\x00\x01\x00\x00\x00\x00;",
    "bad-zero-size.png": png(0, 0, 8, 2, None, idat=zlib.compress(b"", 9)),
}

if __name__ == "__main__":
    for name, text in SCENES.items():
        write("scene", name, text)
    for name, text in TRACES.items():
        write("trace", name, text)
    for name, text in QUERIES.items():
        write("query", name, text)
    for name, data in PNGS.items():
        write("png", name, data)
    for name, data in HTTP.items():
        write("http", name, data.encode("latin-1") if isinstance(data, str) else data)
    print(f"wrote {len(SCENES)} scenes, {len(TRACES)} traces, {len(QUERIES)} queries, {len(PNGS)} PNGs, "
          f"{len(HTTP)} HTTP heads under {HERE}/corpus")
