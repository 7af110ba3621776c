"""LZF decompression (Marc Lehmann's liblzf format), for PCD's binary_compressed data.

Written out here so that every byte of a compressed block is checked as it is unpacked: a back
reference before the start, a run past the end, or an output of the wrong length is an error, not
uninitialised memory. Pure Python: about 0.5 s for a 640 x 480 Kinect frame (2 MB compressed,
920,000 runs and references).
"""

from __future__ import annotations


class LzfError(ValueError):
    """The compressed block is not a valid LZF stream of the stated length."""


def lzf_decompress(src: bytes, out_len: int) -> bytearray:
    """The `out_len` bytes that `src` unpacks to; LzfError if it does not unpack to exactly that."""
    out = bytearray()
    ip, op, n = 0, 0, len(src)
    try:
        while ip < n:
            ctrl = src[ip]
            ip += 1
            if ctrl < 32:                    # a literal run of ctrl + 1 bytes
                end = ip + ctrl + 1
                if end > n:
                    raise LzfError(f"a literal run at byte {ip - 1} goes past the end of the block")
                out += src[ip:end]
                op += end - ip
                ip = end
                continue
            length = ctrl >> 5               # a back reference: length + 2 bytes; 7 means a length byte follows
            if length == 7:
                length += src[ip]
                ip += 1
            start = op - ((ctrl & 0x1F) << 8) - src[ip] - 1
            ip += 1
            length += 2
            if start < 0:
                raise LzfError(f"a back reference at byte {ip - 2} points before the start of the data")
            if op - start >= length:
                out += out[start:start + length]
            else:                            # overlapping: the last (op - start) bytes repeat
                out += (out[start:] * (length // (op - start) + 1))[:length]
            op += length
            # Only references amplify (264 bytes from 3); literals add no more than the block holds.
            if op > out_len:
                raise LzfError(f"unpacks to more than the {out_len:,} bytes stated")
    except IndexError:
        raise LzfError("the block ends inside a back reference") from None
    if op != out_len:
        raise LzfError(f"unpacks to {op:,} bytes, {out_len:,} stated")
    return out
