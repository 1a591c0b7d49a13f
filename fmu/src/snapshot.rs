//! The serialized FMU state: a versioned, size-checked and checksummed byte format, so that
//! truncated, corrupted or foreign bytes are refused instead of read as a state.
//!
//! Layout (little-endian):
//! `magic[8] | format u32 | guid_len u32 | guid | payload_len u64 | payload | fnv1a64 u64`
//! where the checksum covers everything before it.

pub const MAGIC: &[u8; 8] = b"CRANEFMU";
pub const FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StateError {
    Truncated,
    BadMagic,
    Version(u32),
    OtherModel,
    Checksum,
    Mismatch(&'static str),
    TrailingBytes,
    /// A value that fmi2SetXXX or initialisation would refuse, with the reason.
    Invalid(String),
}

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Truncated => write!(f, "serialized FMU state is truncated"),
            Self::BadMagic => write!(f, "bytes are not a serialized FMU state of this exporter"),
            Self::Version(v) => write!(f, "serialized FMU state has format version {v}, expected {FORMAT_VERSION}"),
            Self::OtherModel => write!(f, "serialized FMU state belongs to another model or interface (GUID differs)"),
            Self::Checksum => write!(f, "serialized FMU state is corrupted (checksum mismatch)"),
            Self::Mismatch(what) => write!(f, "serialized FMU state is inconsistent: {what}"),
            Self::TrailingBytes => write!(f, "serialized FMU state has bytes after its end"),
            Self::Invalid(why) => write!(f, "serialized FMU state refused: {why}"),
        }
    }
}

impl std::error::Error for StateError {}

/// Appends little-endian values.
#[derive(Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    pub fn f64(&mut self, x: f64) {
        self.bytes.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    pub fn f64s(&mut self, xs: &[f64]) {
        xs.iter().for_each(|&x| self.f64(x));
    }
    pub fn u64(&mut self, x: u64) {
        self.bytes.extend_from_slice(&x.to_le_bytes());
    }
    pub fn i64(&mut self, x: i64) {
        self.bytes.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u32(&mut self, x: u32) {
        self.bytes.extend_from_slice(&x.to_le_bytes());
    }
    pub fn bool(&mut self, x: bool) {
        self.bytes.push(x as u8);
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.bytes.extend_from_slice(b);
    }
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// Reads what `StateWriter` wrote; every read checks the remaining length.
pub struct StateReader<'a> {
    bytes: &'a [u8],
}

impl<'a> StateReader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        StateReader { bytes }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        if self.bytes.len() < n {
            return Err(StateError::Truncated);
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        Ok(self.take(N)?.try_into().expect("length checked"))
    }
    pub fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }
    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), StateError> {
        for x in out {
            *x = self.f64()?;
        }
        Ok(())
    }
    pub fn u64(&mut self) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn i64(&mut self) -> Result<i64, StateError> {
        Ok(i64::from_le_bytes(self.array()?))
    }
    pub fn u32(&mut self) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn bool(&mut self) -> Result<bool, StateError> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(StateError::Mismatch("boolean byte")),
        }
    }
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        self.take(n)
    }
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

pub(crate) fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

/// Wraps a payload in the header and checksum.
pub fn seal(guid: &str, payload: &[u8]) -> Vec<u8> {
    let mut w = StateWriter::default();
    w.bytes(MAGIC);
    w.u32(FORMAT_VERSION);
    w.u32(guid.len() as u32);
    w.bytes(guid.as_bytes());
    w.u64(payload.len() as u64);
    w.bytes(payload);
    let mut bytes = w.into_bytes();
    let sum = fnv1a_64(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    bytes
}

/// Checks the header and checksum and returns the payload.
pub fn unseal<'a>(guid: &str, bytes: &'a [u8]) -> Result<&'a [u8], StateError> {
    if bytes.len() < MAGIC.len() + 8 {
        return Err(StateError::Truncated);
    }
    if &bytes[..MAGIC.len()] != MAGIC {
        return Err(StateError::BadMagic);
    }
    let mut r = StateReader::new(&bytes[MAGIC.len()..]);
    let version = r.u32()?;
    if version != FORMAT_VERSION {
        return Err(StateError::Version(version));
    }
    let guid_len = r.u32()? as usize;
    let stored_guid = r.bytes(guid_len)?;
    let payload_len = usize::try_from(r.u64()?).map_err(|_| StateError::Truncated)?;
    let payload = r.bytes(payload_len)?;
    let body_len = bytes.len() - r.bytes.len();
    let sum = r.u64()?;
    if !r.is_empty() {
        return Err(StateError::TrailingBytes);
    }
    if fnv1a_64(&bytes[..body_len]) != sum {
        return Err(StateError::Checksum);
    }
    if stored_guid != guid.as_bytes() {
        return Err(StateError::OtherModel);
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let sealed = seal("{g}", b"payload");
        assert_eq!(unseal("{g}", &sealed).unwrap(), b"payload");
    }

    #[test]
    fn every_truncation_and_every_flipped_bit_is_refused() {
        let sealed = seal("{guid}", &[1, 2, 3, 4, 5, 6, 7, 8, 9]);
        for n in 0..sealed.len() {
            assert!(unseal("{guid}", &sealed[..n]).is_err(), "truncated to {n}");
        }
        for i in 0..sealed.len() {
            for bit in 0..8 {
                let mut b = sealed.clone();
                b[i] ^= 1 << bit;
                assert!(unseal("{guid}", &b).is_err(), "byte {i} bit {bit}");
            }
        }
        let mut longer = sealed.clone();
        longer.push(0);
        assert_eq!(unseal("{guid}", &longer), Err(StateError::TrailingBytes));
        assert_eq!(unseal("{other}", &sealed), Err(StateError::OtherModel));
    }
}
