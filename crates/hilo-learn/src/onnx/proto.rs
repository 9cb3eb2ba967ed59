//! The protobuf wire format, encode side only: the few field kinds an ONNX model needs
//! (varints, fixed32 floats, length-delimited strings, bytes and sub-messages), written by hand so
//! that exporting a policy pulls in no protobuf crate.
//!
//! Repeated scalar fields are written unpacked (one key per element): every protobuf parser
//! accepts that form for proto2 and proto3 fields alike.

/// Wire type of varint fields (int32, int64, enums).
const VARINT: u8 = 0;
/// Wire type of strings, bytes, sub-messages.
const LEN: u8 = 2;
/// Wire type of `float` fields.
const FIXED32: u8 = 5;

/// One protobuf message being written, fields in the order they are added.
#[derive(Debug, Clone, Default)]
pub(crate) struct Message {
    buf: Vec<u8>,
}

impl Message {
    /// An empty message.
    pub(crate) fn new() -> Self {
        Message::default()
    }

    /// The encoded bytes.
    pub(crate) fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.buf.push((v as u8 & 0x7f) | 0x80);
            v >>= 7;
        }
        self.buf.push(v as u8);
    }

    fn key(&mut self, field: u32, wire: u8) {
        self.varint(((field as u64) << 3) | wire as u64);
    }

    /// An `int64`/`int32`/enum field (negative values take ten bytes, as protobuf specifies).
    pub(crate) fn int(&mut self, field: u32, v: i64) -> &mut Self {
        self.key(field, VARINT);
        self.varint(v as u64);
        self
    }

    /// A `float` field.
    pub(crate) fn float(&mut self, field: u32, v: f32) -> &mut Self {
        self.key(field, FIXED32);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `bytes` field.
    pub(crate) fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, LEN);
        self.varint(b.len() as u64);
        self.buf.extend_from_slice(b);
        self
    }

    /// A `string` field.
    pub(crate) fn string(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }

    /// A sub-message field.
    pub(crate) fn message(&mut self, field: u32, m: &Message) -> &mut Self {
        self.bytes(field, &m.buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_the_examples_of_the_protobuf_docs() {
        // protobuf.dev "Encoding": field 1 = 150 is 08 96 01; field 2 = "testing" is 12 07 74 65 73 74 69 6e 67
        let mut m = Message::new();
        m.int(1, 150).string(2, "testing");
        assert_eq!(m.into_bytes(), [0x08, 0x96, 0x01, 0x12, 0x07, b't', b'e', b's', b't', b'i', b'n', b'g']);
        // a negative int64 is its two's complement as ten bytes; 300 is ac 02
        let mut m = Message::new();
        m.int(1, -1).int(3, 300);
        assert_eq!(m.into_bytes(), [0x08, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01, 0x18, 0xac, 0x02]);
        // field 16 needs a two-byte key; floats are little-endian fixed32
        let mut m = Message::new();
        m.float(16, 1.0);
        assert_eq!(m.into_bytes(), [0x85, 0x01, 0x00, 0x00, 0x80, 0x3f]);
        // a sub-message is length-delimited
        let mut inner = Message::new();
        inner.int(1, 150);
        let mut m = Message::new();
        m.message(3, &inner);
        assert_eq!(m.into_bytes(), [0x1a, 0x03, 0x08, 0x96, 0x01]);
    }
}
