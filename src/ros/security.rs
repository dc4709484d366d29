//! DDS Security for a node, as rcl sets it up (`rcl/security.c`), and the binding of a robot
//! id to its certificate (docs/SECURITY.md).
//!
//! The environment, read as rcl reads it:
//! - `ROS_SECURITY_ENABLE`: exactly `true` turns security on; anything else leaves it off
//!   (the default).
//! - `ROS_SECURITY_STRATEGY`: `Enforce` refuses to start without the enclave's files;
//!   anything else (rcl's `Permissive`) starts without security when they are missing.
//! - `ROS_SECURITY_KEYSTORE`: the keystore (`crate::ros::keystore`'s layout).
//! - The enclave: `ROS_SECURITY_ENCLAVE_OVERRIDE` if set, else `--ros-args --enclave NAME`,
//!   else `/`; its files are in `<keystore>/enclaves/<enclave>`.
//!
//! The binding: DDS Security's authentication plugin makes every participant's GUID prefix
//! start with 6 bytes taken from the SHA-256 of its certificate's subject name, and refuses a
//! participant whose GUID does not (spec 1.1, 9.3.3, Table 52; rustdds and Cyclone DDS check
//! it in the handshake). So a sample's writer GUID tells whose certificate wrote it, with no
//! look-up: robot `j`'s writers start with the prefix of `CN=/robot_j`. A robot takes offers,
//! and the arena statuses and operations, only from the writer that the robot id in the
//! message names ([`Binding::speaks_for`]); without security nothing is checked.

use anyhow::{Result, bail};
use std::path::PathBuf;

/// A node's security set-up: where its enclave's files are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Secure {
    /// The enclave's name (`/robot_3`).
    pub enclave: String,
    /// Its folder in the keystore.
    pub dir: PathBuf,
}

/// The security that `ROS_SECURITY_*` and `--enclave` (`enclave_arg`) ask for, from the
/// process's environment.
pub fn from_env(enclave_arg: Option<&str>) -> Result<Option<Secure>> {
    resolve(|k| std::env::var(k).ok(), enclave_arg)
}

/// [`from_env`] with the environment given (`var`), as rcl resolves it.
pub fn resolve(
    var: impl Fn(&str) -> Option<String>,
    enclave_arg: Option<&str>,
) -> Result<Option<Secure>> {
    if var("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
        return Ok(None);
    }
    let enforce = var("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
    let enclave = var("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .filter(|e| !e.is_empty())
        .or_else(|| enclave_arg.map(String::from))
        .unwrap_or_else(|| "/".into());
    let keystore = var("ROS_SECURITY_KEYSTORE").filter(|k| !k.is_empty());
    let dir =
        keystore.map(|k| crate::ros::keystore::enclave_dir(std::path::Path::new(&k), &enclave));
    match dir {
        Some(dir) if dir.is_dir() => Ok(Some(Secure { enclave, dir })),
        _ if !enforce => {
            log::warn!(
                "ROS_SECURITY_ENABLE=true but no files for enclave {enclave} (ROS_SECURITY_KEYSTORE \
                 = {:?}): running without security (ROS_SECURITY_STRATEGY is not Enforce)",
                var("ROS_SECURITY_KEYSTORE").unwrap_or_default()
            );
            Ok(None)
        }
        Some(dir) => bail!(
            "SECURITY ERROR: no folder for enclave {enclave} at {} (ROS_SECURITY_STRATEGY=Enforce; \
             make it with `evoswarm keystore enclave KEYSTORE {enclave}`)",
            dir.display()
        ),
        None => bail!(
            "SECURITY ERROR: ROS_SECURITY_KEYSTORE is not set (ROS_SECURITY_ENABLE=true, \
             ROS_SECURITY_STRATEGY=Enforce)"
        ),
    }
}

/// The ROS arguments that give a node its enclave, as a `--ros-args` section of their own
/// (at the end of a command line that has no other).
pub fn enclave_args(enclave: &str) -> [String; 3] {
    ["--ros-args".into(), "--enclave".into(), enclave.into()]
}

/// `b` with the DDS Security plugins on, configured from `s`'s enclave files (rmw's names:
/// `cert.pem`, `key.pem`, `governance.p7s`, `permissions.p7s`, the two CA certificates).
pub fn builder(
    b: rustdds::DomainParticipantBuilder,
    s: &Secure,
) -> rustdds::DomainParticipantBuilder {
    b.builtin_security(
        rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
            &s.dir,
            String::new(),
        ),
    )
}

/// The first 6 bytes of the GUID prefix of a participant whose certificate's subject is `CN=cn`
/// (DDS Security 1.1, Table 52: bit 47 set, then the first 47 bits of SHA-256 of the subject's
/// DER).
pub fn guid_start(cn: &str) -> Result<[u8; 6]> {
    let der = crate::ros::keystore::name(cn)?.to_der()?;
    let h = openssl::sha::sha256(&der);
    let x = (u64::from_be_bytes(h[..8].try_into().expect("8 bytes")) >> 1) | (1 << 63);
    let mut out = [0; 6];
    out.copy_from_slice(&x.to_be_bytes()[..6]);
    Ok(out)
}

/// Which writer may speak for which robot: in a secure swarm, robot `j`'s messages come only
/// from a participant with robot `j`'s certificate. Without security, anyone may.
#[derive(Clone, Debug, Default)]
pub struct Binding {
    /// Robot `j`'s GUID start at `[j]`; empty: no security, nothing checked.
    starts: Vec<[u8; 6]>,
}

impl Binding {
    /// The binding of a swarm of `robots` (checked when `secure`).
    pub fn new(secure: bool, robots: usize) -> Result<Binding> {
        let starts = match secure {
            true => (0..robots)
                .map(|j| guid_start(&format!("/robot_{j}")))
                .collect::<Result<_>>()?,
            false => Vec::new(),
        };
        Ok(Binding { starts })
    }

    pub fn checks(&self) -> bool {
        !self.starts.is_empty()
    }

    /// Whether the writer `gid` (a sample's publisher GID: its GUID's 16 bytes first) may
    /// speak for robot `robot`.
    pub fn speaks_for(&self, gid: &ros2_client::Gid, robot: u32) -> bool {
        self.of(robot).allows(gid)
    }

    /// The check for the arena's writers (the relayed offers), in a secure swarm (`secure`)
    /// or not.
    pub fn arena(secure: bool) -> Result<WriterCheck> {
        Ok(WriterCheck(match secure {
            true => Some(guid_start(crate::protocol::topics::ARENA_ENCLAVE)?),
            false => None,
        }))
    }

    /// The check for robot `robot`'s writers alone (small, for a stream of its topic).
    pub fn of(&self, robot: u32) -> WriterCheck {
        match self.checks() {
            false => WriterCheck(None),
            true => WriterCheck(Some(
                self.starts.get(robot as usize).copied().unwrap_or([0; 6]),
            )),
        }
    }
}

/// One robot's writers ([`Binding::of`]): `None`, anyone (no security).
#[derive(Clone, Copy, Debug)]
pub struct WriterCheck(Option<[u8; 6]>);

impl WriterCheck {
    pub fn allows(&self, gid: &ros2_client::Gid) -> bool {
        // A GUID start has its top bit set, so the [0; 6] of an unknown robot matches nobody.
        self.0.is_none_or(|s| gid.as_bytes()[..6] == s[..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn security_is_on_only_for_exactly_true() {
        for v in ["1", "TRUE", "yes", ""] {
            let r = resolve(env(&[("ROS_SECURITY_ENABLE", v)]), Some("/robot_0")).unwrap();
            assert_eq!(r, None, "{v}");
        }
    }

    #[test]
    fn the_enclave_comes_from_the_override_then_the_argument() {
        let d = tempfile::tempdir().unwrap();
        let ks = d.path().to_str().unwrap();
        for e in ["robot_1", "tools"] {
            std::fs::create_dir_all(d.path().join("enclaves").join(e)).unwrap();
        }
        let on = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", ks),
        ];
        let s = resolve(env(&on), Some("/robot_1")).unwrap().unwrap();
        assert_eq!(s.enclave, "/robot_1");
        assert_eq!(s.dir, d.path().join("enclaves/robot_1"));
        let mut over = on.to_vec();
        over.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", "/tools"));
        let s = resolve(env(&over), Some("/robot_1")).unwrap().unwrap();
        assert_eq!(s.enclave, "/tools");
        // Missing files: permissive starts without security, Enforce refuses and says where.
        assert_eq!(resolve(env(&on), Some("/robot_2")).unwrap(), None);
        let mut enforce = on.to_vec();
        enforce.push(("ROS_SECURITY_STRATEGY", "Enforce"));
        let e = resolve(env(&enforce), Some("/robot_2"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/robot_2") && e.contains("enclaves/robot_2"),
            "{e}"
        );
        let no_keystore = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ];
        let e = resolve(env(&no_keystore), None).unwrap_err().to_string();
        assert!(e.contains("ROS_SECURITY_KEYSTORE"), "{e}");
    }

    #[test]
    fn the_guid_start_is_the_subjects_hash_with_the_top_bit_set() {
        let a = guid_start("/robot_0").unwrap();
        let b = guid_start("/robot_1").unwrap();
        assert_ne!(a, b);
        assert!(a[0] & 0x80 != 0 && b[0] & 0x80 != 0);
        let bind = Binding::new(true, 2).unwrap();
        let mut g = [0u8; 24];
        g[..6].copy_from_slice(&b);
        let gid = gid_of(g);
        assert!(bind.speaks_for(&gid, 1));
        assert!(!bind.speaks_for(&gid, 0));
        assert!(!bind.speaks_for(&gid, 7));
        assert!(Binding::new(false, 2).unwrap().speaks_for(&gid, 0));
    }

    fn gid_of(bytes: [u8; 24]) -> ros2_client::Gid {
        let mut g = [0u8; 16];
        g.copy_from_slice(&bytes[..16]);
        ros2_client::Gid::from(rustdds::GUID::from_bytes(g))
    }
}
