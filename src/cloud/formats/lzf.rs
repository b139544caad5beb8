//! LZF (Marc Lehmann's liblzf), the compression of PCD's `DATA binary_compressed`.
//!
//! A stream is a sequence of runs. A control byte `c < 32` is followed by `c + 1` literal
//! bytes. Otherwise `len = c >> 5` (with `len == 7`, the next byte is added), the back
//! reference's offset is `((c & 31) << 8) + next byte + 1` bytes behind the output's end,
//! and `len + 2` bytes are copied from there, one at a time (the copy may overlap itself).

/// The longest back reference: `7 + 255 + 2` bytes.
const MAX_REF: usize = 264;
/// The farthest back reference: 8 KiB.
const MAX_OFFSET: usize = 1 << 13;
/// The longest literal run.
const MAX_LITERAL: usize = 32;

/// Decompresses `input` into exactly `expected` bytes, or says where the stream is broken.
pub(crate) fn decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(expected);
    let mut ip = 0;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            let run = input
                .get(ip..ip + len)
                .ok_or_else(|| format!("byte {ip}: a literal run of {len} bytes passes the end"))?;
            out.extend_from_slice(run);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input
                    .get(ip)
                    .ok_or_else(|| format!("byte {ip}: a back reference is cut short"))?
                    as usize;
                ip += 1;
            }
            let low = *input
                .get(ip)
                .ok_or_else(|| format!("byte {ip}: a back reference is cut short"))?
                as usize;
            ip += 1;
            let back = ((ctrl & 31) << 8) + low + 1;
            let start = out.len().checked_sub(back).ok_or_else(|| {
                format!(
                    "byte {ip}: a back reference {back} bytes behind only {} bytes of output",
                    out.len()
                )
            })?;
            for k in 0..len + 2 {
                out.push(out[start + k]);
            }
        }
        if out.len() > expected {
            return Err(format!(
                "the stream holds more than the {expected} bytes the header declares"
            ));
        }
    }
    if out.len() != expected {
        return Err(format!(
            "the stream holds {} bytes, the header declares {expected}",
            out.len()
        ));
    }
    Ok(out)
}

/// Compresses `input`: greedy matching of 3-byte prefixes through a hash table, as liblzf
/// does (not its exact bytes, but any LZF reader decodes them).
pub(crate) fn compress(input: &[u8]) -> Vec<u8> {
    const HASH_BITS: u32 = 14;
    let mut table = vec![usize::MAX; 1 << HASH_BITS];
    let hash = |p: &[u8]| -> usize {
        let v = (p[0] as u32) << 16 | (p[1] as u32) << 8 | p[2] as u32;
        (v.wrapping_mul(2_654_435_761) >> (32 - HASH_BITS)) as usize
    };
    let mut out = Vec::with_capacity(input.len() + input.len() / 32 + 1);
    let mut literal_start = 0;
    let flush = |out: &mut Vec<u8>, from: usize, to: usize| {
        for chunk in input[from..to].chunks(MAX_LITERAL) {
            out.push((chunk.len() - 1) as u8);
            out.extend_from_slice(chunk);
        }
    };
    let mut ip = 0;
    while ip + 2 < input.len() {
        let h = hash(&input[ip..]);
        let candidate = table[h];
        table[h] = ip;
        if candidate != usize::MAX
            && ip - candidate <= MAX_OFFSET
            && input[candidate..candidate + 3] == input[ip..ip + 3]
        {
            let mut len = 3;
            while len < MAX_REF
                && ip + len < input.len()
                && input[candidate + len] == input[ip + len]
            {
                len += 1;
            }
            flush(&mut out, literal_start, ip);
            let back = ip - candidate - 1;
            let stored = len - 2;
            if stored < 7 {
                out.push(((stored << 5) | (back >> 8)) as u8);
            } else {
                out.push(((7 << 5) | (back >> 8)) as u8);
                out.push((stored - 7) as u8);
            }
            out.push((back & 0xff) as u8);
            ip += len;
            literal_start = ip;
        } else {
            ip += 1;
        }
    }
    flush(&mut out, literal_start, input.len());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(data: &[u8]) -> usize {
        let packed = compress(data);
        assert_eq!(decompress(&packed, data.len()).unwrap(), data);
        packed.len()
    }

    #[test]
    fn compressed_data_decompresses_to_itself() {
        assert_eq!(round_trip(&[]), 0);
        assert_eq!(round_trip(b"a"), 2);
        round_trip(b"abcabcabcabcabcabcabcabcabc");
        // Repetitive data shrinks, long matches and far references included.
        let floats: Vec<u8> = (0..20_000u32)
            .flat_map(|i| ((i % 100) as f32 * 0.01).to_le_bytes())
            .collect();
        assert!(round_trip(&floats) < floats.len() / 2);
        let runs = vec![7u8; 5000];
        assert!(round_trip(&runs) < 100);
        // Noise does not, but still round-trips.
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let noise: Vec<u8> = (0..10_000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        round_trip(&noise);
    }

    #[test]
    fn a_hand_made_stream_decodes_as_the_format_says() {
        // "abc" literally, then a back reference of 6 bytes at offset 3: "abcabcabc".
        let stream = [2, b'a', b'b', b'c', (4 << 5), 2];
        assert_eq!(decompress(&stream, 9).unwrap(), b"abcabcabc");
        // A long reference: len 7 + 3 extra, so 12 bytes of one repeated byte.
        let stream = [0, b'z', (7 << 5), 3, 0];
        assert_eq!(decompress(&stream, 13).unwrap(), vec![b'z'; 13]);
    }

    #[test]
    fn broken_streams_are_errors() {
        assert!(decompress(&[5, b'a'], 6)
            .unwrap_err()
            .contains("passes the end"));
        assert!(decompress(&[0, b'a', 0x20, 9], 3)
            .unwrap_err()
            .contains("behind"));
        assert!(decompress(&[0, b'a'], 2)
            .unwrap_err()
            .contains("declares 2"));
        assert!(decompress(&[1, b'a', b'b'], 1)
            .unwrap_err()
            .contains("more than"));
    }
}
