//! The four ROS 2 messages kinedec reads, in the CDR serialisation ROS 2 writes (XCDR1, the
//! OMG DDS "plain CDR" of rmw's Fast DDS and Cyclone DDS), and the two it writes.
//!
//! A serialised message starts with a 4-byte encapsulation header: `00 00` big-endian plain
//! CDR, `00 01` little-endian, then two option bytes. The body follows, every primitive aligned
//! to its own size counted from the end of the header (doubles to 8). Strings are a `u32`
//! length that counts a terminating NUL, then the bytes and the NUL; sequences a `u32` count,
//! then the elements. XCDR2 (headers `00 06` … `00 0b`) aligns doubles to 4 and may carry
//! member headers: it is refused by name, like parameter-list CDR (`00 02`, `00 03`), rather
//! than misread.
//!
//! Every count is checked against the bytes left before anything is allocated, so a corrupt
//! message is an error naming the field, never a large allocation.

use kinedec_lie::{Matrix3, Se3, Vector3};
use nalgebra::{Quaternion, UnitQuaternion};

/// Why a message could not be decoded: the field and what was wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CdrError(pub String);

fn err<T>(text: impl Into<String>) -> Result<T, CdrError> {
    Err(CdrError(text.into()))
}

/// A ROS time stamp (`builtin_interfaces/msg/Time`) in seconds.
pub fn stamp_seconds(sec: i32, nanosec: u32) -> f64 {
    f64::from(sec) + f64::from(nanosec) * 1e-9
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The stamp, seconds (`sec + nanosec·10⁻⁹`).
    pub stamp: f64,
    /// `frame_id`.
    pub frame_id: String,
}

/// `sensor_msgs/msg/JointState` (velocities and efforts are not needed and not kept).
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// The header.
    pub header: Header,
    /// Joint names, in message order.
    pub name: Vec<String>,
    /// Positions, radians or metres, one per name.
    pub position: Vec<f64>,
}

/// One transform of a `tf2_msgs/msg/TFMessage` (`geometry_msgs/msg/TransformStamped`).
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    /// The header; `frame_id` is the parent frame.
    pub header: Header,
    /// The child frame.
    pub child: String,
    /// `parent_T_child`.
    pub pose: Se3,
}

/// A little reader over a CDR body with its byte order.
struct Reader<'a> {
    body: &'a [u8],
    at: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    /// Reads the encapsulation header of `data`.
    fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        let Some(head) = data.get(..4) else {
            return err(format!(
                "{} bytes, shorter than the 4-byte CDR header",
                data.len()
            ));
        };
        let little = match (head[0], head[1]) {
            (0, 0) => false,
            (0, 1) => true,
            (0, 2) | (0, 3) => return err("parameter-list CDR (PL_CDR) is not supported"),
            (0, 6..=11) => {
                return err(format!(
                    "XCDR2 encapsulation 0x{:02x}{:02x} is not supported (plain XCDR1 only, as ROS 2 writes)",
                    head[0], head[1]
                ));
            }
            (a, b) => return err(format!("unknown CDR encapsulation 0x{a:02x}{b:02x}")),
        };
        Ok(Reader {
            body: &data[4..],
            at: 0,
            little,
        })
    }

    fn take(&mut self, n: usize, align: usize, what: &str) -> Result<&'a [u8], CdrError> {
        let start = self.at.div_ceil(align) * align;
        match start.checked_add(n).filter(|&end| end <= self.body.len()) {
            Some(end) => {
                self.at = end;
                Ok(&self.body[start..end])
            }
            None => err(format!(
                "the message ends inside {what} (byte {start} of {})",
                self.body.len()
            )),
        }
    }

    fn u32(&mut self, what: &str) -> Result<u32, CdrError> {
        let b: [u8; 4] = self.take(4, 4, what)?.try_into().expect("4 bytes");
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn i32(&mut self, what: &str) -> Result<i32, CdrError> {
        Ok(self.u32(what)? as i32)
    }

    fn f64(&mut self, what: &str) -> Result<f64, CdrError> {
        let b: [u8; 8] = self.take(8, 8, what)?.try_into().expect("8 bytes");
        let v = if self.little {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        };
        if !v.is_finite() {
            return err(format!("{what} is {v}"));
        }
        Ok(v)
    }

    /// A sequence count, checked against the bytes left at `min_size` bytes per element.
    fn count(&mut self, min_size: usize, what: &str) -> Result<usize, CdrError> {
        let n = self.u32(what)? as usize;
        let left = self.body.len() - self.at;
        if n.saturating_mul(min_size) > left {
            return err(format!(
                "{what} claims {n} elements, the message has {left} bytes left"
            ));
        }
        Ok(n)
    }

    fn string(&mut self, what: &str) -> Result<String, CdrError> {
        let n = self.count(1, what)?;
        if n == 0 {
            // Some writers send an empty string as length 0, without the NUL.
            return Ok(String::new());
        }
        let bytes = self.take(n, 1, what)?;
        let Some((&0, text)) = bytes.split_last() else {
            return err(format!("{what} is not NUL-terminated"));
        };
        match std::str::from_utf8(text) {
            Ok(s) => Ok(s.to_owned()),
            Err(_) => err(format!("{what} is not UTF-8")),
        }
    }

    fn header(&mut self) -> Result<Header, CdrError> {
        let sec = self.i32("header.stamp.sec")?;
        let nanosec = self.u32("header.stamp.nanosec")?;
        if nanosec >= 1_000_000_000 {
            return err(format!("header.stamp.nanosec = {nanosec} is not below 10⁹"));
        }
        let frame_id = self.string("header.frame_id")?;
        Ok(Header {
            stamp: stamp_seconds(sec, nanosec),
            frame_id,
        })
    }

    fn vector(&mut self, what: &str) -> Result<Vector3<f64>, CdrError> {
        Ok(Vector3::new(
            self.f64(&format!("{what}.x"))?,
            self.f64(&format!("{what}.y"))?,
            self.f64(&format!("{what}.z"))?,
        ))
    }

    /// `position` then `orientation` (`x, y, z, w`): a pose, the quaternion normalised when
    /// its norm is within [`QUATERNION_SLACK`] of 1.
    fn pose(&mut self, position: &str, orientation: &str) -> Result<Se3, CdrError> {
        let t = self.vector(position)?;
        let x = self.f64(&format!("{orientation}.x"))?;
        let y = self.f64(&format!("{orientation}.y"))?;
        let z = self.f64(&format!("{orientation}.z"))?;
        let w = self.f64(&format!("{orientation}.w"))?;
        let q = Quaternion::new(w, x, y, z);
        let norm = q.norm();
        if (norm - 1.0).abs() > QUATERNION_SLACK {
            return err(format!(
                "{orientation} (x, y, z, w) = ({x}, {y}, {z}, {w}) has norm {norm}, not 1"
            ));
        }
        let r: Matrix3<f64> = UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner();
        Ok(Se3::from_parts_unchecked(r, t))
    }
}

/// Largest `|‖q‖ − 1|` of a message's quaternion that is normalised rather than refused
/// (trackers publish single-precision quaternions widened to double).
pub const QUATERNION_SLACK: f64 = 1e-3;

/// Decodes a `sensor_msgs/msg/JointState`; names and positions must be as many.
pub fn joint_state(data: &[u8]) -> Result<JointState, CdrError> {
    let mut r = Reader::new(data)?;
    let header = r.header()?;
    let n = r.count(4, "name")?;
    let mut name = Vec::with_capacity(n);
    for i in 0..n {
        name.push(r.string(&format!("name[{i}]"))?);
    }
    let m = r.count(8, "position")?;
    let mut position = Vec::with_capacity(m);
    for i in 0..m {
        position.push(r.f64(&format!("position[{i}]"))?);
    }
    if m != n {
        return err(format!("{n} joint names but {m} positions"));
    }
    Ok(JointState {
        header,
        name,
        position,
    })
}

/// Decodes a `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped(data: &[u8]) -> Result<(Header, Se3), CdrError> {
    let mut r = Reader::new(data)?;
    let header = r.header()?;
    let pose = r.pose("pose.position", "pose.orientation")?;
    Ok((header, pose))
}

/// Decodes a `geometry_msgs/msg/PointStamped`.
pub fn point_stamped(data: &[u8]) -> Result<(Header, Vector3<f64>), CdrError> {
    let mut r = Reader::new(data)?;
    let header = r.header()?;
    Ok((header, r.vector("point")?))
}

/// Decodes a `tf2_msgs/msg/TFMessage`.
pub fn tf_message(data: &[u8]) -> Result<Vec<Transform>, CdrError> {
    let mut r = Reader::new(data)?;
    // A transform is at least a header (12 bytes), a child (4) and 7 doubles.
    let n = r.count(72, "transforms")?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let header = r.header()?;
        let child = r.string("child_frame_id")?;
        let pose = r.pose("transform.translation", "transform.rotation")?;
        out.push(Transform {
            header,
            child,
            pose,
        });
    }
    Ok(out)
}

/// A little-endian XCDR1 writer (what rmw writes on x86 and ARM).
struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn new() -> Self {
        Writer {
            buf: vec![0, 1, 0, 0],
        }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    fn header(&mut self, stamp_ns: u64, frame_id: &str) {
        self.u32((stamp_ns / 1_000_000_000) as u32);
        self.u32((stamp_ns % 1_000_000_000) as u32);
        self.string(frame_id);
    }
}

/// Serialises a `sensor_msgs/msg/JointState` with positions only (empty velocity and effort),
/// stamped `stamp_ns` nanoseconds.
pub fn encode_joint_state(stamp_ns: u64, names: &[String], position: &[f64]) -> Vec<u8> {
    let mut w = Writer::new();
    w.header(stamp_ns, "");
    w.u32(names.len() as u32);
    for n in names {
        w.string(n);
    }
    w.u32(position.len() as u32);
    for &p in position {
        w.f64(p);
    }
    w.u32(0);
    w.u32(0);
    w.buf
}

/// Serialises a `geometry_msgs/msg/PoseStamped` of `pose` in `frame_id`.
pub fn encode_pose_stamped(stamp_ns: u64, frame_id: &str, pose: &Se3) -> Vec<u8> {
    let mut w = Writer::new();
    w.header(stamp_ns, frame_id);
    let t = pose.translation();
    let q = UnitQuaternion::from_matrix(pose.rotation());
    for v in [t.x, t.y, t.z, q.i, q.j, q.k, q.w] {
        w.f64(v);
    }
    w.buf
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_states_round_trip_and_big_endian_reads_the_same() {
        let names = vec!["shoulder".to_owned(), "elbow_joint".to_owned()];
        let le = encode_joint_state(12_500_000_000, &names, &[0.25, -1.5]);
        let js = joint_state(&le).unwrap();
        assert_eq!(js.header.stamp, 12.5);
        assert_eq!(js.name, names);
        assert_eq!(js.position, vec![0.25, -1.5]);
        // The same message big-endian, written by hand: header 00 00, then the body.
        let mut be = vec![0u8, 0, 0, 0];
        be.extend(12u32.to_be_bytes());
        be.extend(500_000_000u32.to_be_bytes());
        be.extend(1u32.to_be_bytes());
        be.push(0);
        be.extend([0, 0, 0]); // pad to 4
        be.extend(2u32.to_be_bytes());
        for n in &names {
            be.extend((n.len() as u32 + 1).to_be_bytes());
            be.extend(n.as_bytes());
            be.push(0);
            while !(be.len() - 4).is_multiple_of(4) {
                be.push(0);
            }
        }
        be.extend(2u32.to_be_bytes());
        while !(be.len() - 4).is_multiple_of(8) {
            be.push(0);
        }
        be.extend(0.25f64.to_be_bytes());
        be.extend((-1.5f64).to_be_bytes());
        assert_eq!(joint_state(&be).unwrap(), js);
    }

    #[test]
    fn poses_round_trip() {
        let pose = Se3::from_parts_unchecked(
            kinedec_lie::so3::exp(&Vector3::new(0.3, -0.2, 0.9)),
            Vector3::new(0.1, 0.2, -0.3),
        );
        let (h, p) = pose_stamped(&encode_pose_stamped(7_250_000_000, "world", &pose)).unwrap();
        assert_eq!(h.frame_id, "world");
        assert_eq!(h.stamp, 7.25);
        assert!((p.to_homogeneous() - pose.to_homogeneous()).norm() < 1e-14);
    }

    #[test]
    fn bad_messages_name_the_field() {
        let names = vec!["a".to_owned()];
        let msg = encode_joint_state(0, &names, &[1.0]);
        let cut = joint_state(&msg[..msg.len() - 10]).unwrap_err().0;
        assert!(cut.contains("position claims 1 elements"), "{cut}");
        let mut xcdr2 = msg.clone();
        xcdr2[1] = 7;
        assert!(joint_state(&xcdr2).unwrap_err().0.contains("XCDR2"));
        let mut huge = msg.clone();
        huge[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = joint_state(&huge).unwrap_err().0;
        assert!(e.contains("claims 4294967295 elements"), "{e}");
        let mismatch = encode_joint_state(0, &names, &[1.0, 2.0]);
        assert!(
            joint_state(&mismatch)
                .unwrap_err()
                .0
                .contains("1 joint names but 2")
        );
        let bad_q = {
            let mut m = encode_pose_stamped(0, "", &Se3::identity());
            let n = m.len();
            m[n - 8..].copy_from_slice(&2.0f64.to_le_bytes());
            m
        };
        assert!(pose_stamped(&bad_q).unwrap_err().0.contains("norm 2"));
        assert!(tf_message(&[0, 1]).is_err());
    }
}
