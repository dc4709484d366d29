//! DDS Security keystores in the SROS2 layout (`ros2 security create_keystore` /
//! `create_enclave`), made for a swarm: one certificate authority, a governance document that
//! admits only authenticated participants, and an enclave per role whose permissions say what
//! that role may publish and read (docs/SECURITY.md has the threat model).
//!
//! ```text
//! DIR/
//!   public/   ca.cert.pem, identity_ca.cert.pem, permissions_ca.cert.pem   (one CA, as SROS2)
//!   private/  ca.key.pem, identity_ca.key.pem, permissions_ca.key.pem      (stays on the admin's host)
//!   enclaves/ governance.xml, governance.p7s
//!     robot_<i>/  cert.pem key.pem identity_ca.cert.pem permissions_ca.cert.pem
//!                 governance.p7s permissions.xml permissions.p7s           (copies, not symlinks:
//!     arena/      …                                                         an enclave folder is
//!     tools/      …                                                         what goes onto a robot)
//! ```
//!
//! Roles (the enclave's name decides): `/robot_<i>` publishes its own `operation`, `status`,
//! `cmd_vel` and the shared `genome_offers`, and reads its own namespace, the offers and
//! `/clock`; `/arena` alone publishes perceptions, the standard body's topics, `/clock` and the
//! tool topics, and reads everything; any other name is a tools enclave, which reads everything
//! and publishes nothing but ROS 2's own bookkeeping. Each certificate's subject is
//! `CN=<enclave>` (SROS2's), which is what binds a robot's DDS identity to its id
//! (`crate::ros::security`).
//!
//! The cryptography is OpenSSL's (the library rustdds's security plugins use): ECDSA on
//! prime256v1 with SHA-256, S/MIME signatures in clear-text multipart form (SROS2's `smime
//! -sign -text`).

use anyhow::{Context, Result, anyhow, bail};
use openssl::asn1::{Asn1Integer, Asn1Time};
use openssl::bn::BigNum;
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::BasicConstraints;
use openssl::x509::{X509, X509Name, X509NameBuilder};
use std::path::{Path, PathBuf};

/// How the swarm's traffic is protected (the governance document's protection kinds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Protection {
    /// Discovery, liveliness and every topic's submessages signed (HMAC with per-pair keys):
    /// authenticity and integrity, readable on the wire.
    #[default]
    Sign,
    /// The same, encrypted (AES-GCM): also confidential.
    Encrypt,
}

impl Protection {
    fn kind(self) -> &'static str {
        match self {
            Protection::Sign => "SIGN",
            Protection::Encrypt => "ENCRYPT",
        }
    }
}

/// What an enclave may do, from its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Role {
    Robot(u32),
    Arena,
    Tools,
}

impl Role {
    /// `/robot_<i>` → a robot, `/arena` → the arena, anything else → a tools enclave.
    pub fn of(enclave: &str) -> Role {
        match enclave {
            "/arena" => Role::Arena,
            e => match e.strip_prefix("/robot_").and_then(|i| i.parse().ok()) {
                Some(i) => Role::Robot(i),
                None => Role::Tools,
            },
        }
    }
}

/// The largest swarm a keystore is made for (each robot is an enclave and a key pair).
pub const MAX_ROBOTS: usize = 10_000;
/// The DDS domains a keystore's documents cover: 0..=230, the most the DDS Security schemas
/// allow (`DomainId` is `maxInclusive 230` in omg_shared_ca_*.xsd; Cyclone DDS refuses a
/// document that names 231 or 232, rustdds does not check). ROS 2 domains 231 and 232 cannot
/// be secured with these documents.
const DOMAINS: (u16, u16) = (0, 230);
/// The CA's subject.
const CA_NAME: &str = "evoswarm CA";

/// The certificates' validity.
#[derive(Clone, Copy, Debug)]
pub struct Validity {
    /// Days from now the certificates and permissions are valid.
    pub days: u32,
    /// Make a certificate that expired yesterday, its permissions still valid (a test of a
    /// swarm refusing it).
    pub expired: bool,
}

impl Default for Validity {
    fn default() -> Self {
        Validity {
            days: 3650,
            expired: false,
        }
    }
}

impl Validity {
    /// (not before, not after) as Unix seconds.
    fn window(&self) -> Result<(i64, i64)> {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .context("reading the system clock")?
            .as_secs() as i64;
        let day = 86_400;
        Ok(match self.expired {
            true => (now - 30 * day, now - day),
            false => (now - day, now + i64::from(self.days) * day),
        })
    }
}

/// Makes a keystore for `robots` robots in `dir` (which must not exist or be empty): the CA,
/// the governance, and the enclaves `/robot_0` … `/robot_<N-1>`, `/arena` and `/tools`.
pub fn create(dir: &Path, robots: usize, protection: Protection, validity: Validity) -> Result<()> {
    if robots == 0 || robots > MAX_ROBOTS {
        bail!("--robots = {robots} is out of range (allowed: 1..={MAX_ROBOTS})");
    }
    if dir.exists()
        && std::fs::read_dir(dir)
            .with_context(|| format!("reading {}", dir.display()))?
            .next()
            .is_some()
    {
        bail!(
            "{} is not empty: a keystore is made in a new folder (add enclaves to an existing one \
             with `evoswarm keystore enclave`)",
            dir.display()
        );
    }
    for sub in ["public", "private", "enclaves"] {
        std::fs::create_dir_all(dir.join(sub))
            .with_context(|| format!("creating {}", dir.join(sub).display()))?;
    }
    let key = new_key()?;
    let name = name(CA_NAME)?;
    let ca = certificate(&name, &name, &key, &key, validity, true)?;
    let ca_pem = ca.to_pem()?;
    let key_pem = key.private_key_to_pem_pkcs8()?;
    for f in ["ca", "identity_ca", "permissions_ca"] {
        write(&dir.join(format!("public/{f}.cert.pem")), &ca_pem)?;
        write_private(&dir.join(format!("private/{f}.key.pem")), &key_pem)?;
    }
    let gov = governance(protection);
    write(&dir.join("enclaves/governance.xml"), gov.as_bytes())?;
    write(
        &dir.join("enclaves/governance.p7s"),
        &sign(&ca, &key, gov.as_bytes())?,
    )?;
    let mut names: Vec<String> = (0..robots).map(|i| format!("/robot_{i}")).collect();
    names.push("/arena".into());
    names.push("/tools".into());
    let ca = Ca { cert: ca, key };
    for n in &names {
        enclave_with(dir, &ca, n, validity)?;
    }
    Ok(())
}

/// The keystore's CA, read back for a new enclave.
struct Ca {
    cert: X509,
    key: PKey<Private>,
}

impl Ca {
    fn read(keystore: &Path) -> Result<Ca> {
        let cert = std::fs::read(keystore.join("public/permissions_ca.cert.pem"))
            .with_context(|| format!("{} is not a keystore", keystore.display()))?;
        let key =
            std::fs::read(keystore.join("private/permissions_ca.key.pem")).with_context(|| {
                format!(
                    "{} has no CA key (private/permissions_ca.key.pem): enclaves are made where \
                     the CA's key is",
                    keystore.display()
                )
            })?;
        Ok(Ca {
            cert: X509::from_pem(&cert).context("reading the CA certificate")?,
            key: PKey::private_key_from_pem(&key).context("reading the CA key")?,
        })
    }
}

/// Adds (or renews) enclave `name` (`/robot_<i>`, `/arena` or a tools name) to `keystore`.
pub fn enclave(keystore: &Path, name: &str, validity: Validity) -> Result<PathBuf> {
    let ca = Ca::read(keystore)?;
    enclave_with(keystore, &ca, name, validity)
}

fn enclave_with(keystore: &Path, ca: &Ca, name: &str, validity: Validity) -> Result<PathBuf> {
    check_enclave_name(name)?;
    let dir = enclave_dir(keystore, name);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let key = new_key()?;
    let cert = certificate(
        &self::name(name)?,
        ca.cert.subject_name(),
        &key,
        &ca.key,
        validity,
        false,
    )?;
    write(&dir.join("cert.pem"), &cert.to_pem()?)?;
    write_private(&dir.join("key.pem"), &key.private_key_to_pem_pkcs8()?)?;
    let ca_pem = ca.cert.to_pem()?;
    write(&dir.join("identity_ca.cert.pem"), &ca_pem)?;
    write(&dir.join("permissions_ca.cert.pem"), &ca_pem)?;
    let gov = std::fs::read(keystore.join("enclaves/governance.p7s"))
        .with_context(|| format!("reading {}/enclaves/governance.p7s", keystore.display()))?;
    write(&dir.join("governance.p7s"), &gov)?;
    // An expired certificate keeps valid permissions: what the swarm must refuse is the
    // identity itself.
    let perms = permissions(
        name,
        Validity {
            expired: false,
            ..validity
        },
    )?;
    write(&dir.join("permissions.xml"), perms.as_bytes())?;
    write(
        &dir.join("permissions.p7s"),
        &sign(&ca.cert, &ca.key, perms.as_bytes())?,
    )?;
    Ok(dir)
}

/// An enclave's folder: `<keystore>/enclaves<name>` (rcl's rule).
pub fn enclave_dir(keystore: &Path, name: &str) -> PathBuf {
    keystore.join("enclaves").join(name.trim_start_matches('/'))
}

/// An enclave name is absolute and made of ROS name tokens (`/robot_3`, `/fleet/arena`).
fn check_enclave_name(name: &str) -> Result<()> {
    let ok = name.starts_with('/')
        && name.len() > 1
        && name[1..].split('/').all(|t| {
            !t.is_empty()
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    match ok {
        true => Ok(()),
        false => Err(anyhow!(
            "enclave {name:?} is not a valid name (allowed: an absolute ROS name such as \
             /robot_3, /arena or /tools)"
        )),
    }
}

fn new_key() -> Result<PKey<Private>> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)?;
    Ok(PKey::from_ec_key(EcKey::generate(&group)?)?)
}

/// The X.509 name `CN=<cn>`, as SROS2 makes it.
pub fn name(cn: &str) -> Result<X509Name> {
    let mut b = X509NameBuilder::new()?;
    b.append_entry_by_nid(Nid::COMMONNAME, cn)?;
    Ok(b.build())
}

fn certificate(
    subject: &X509Name,
    issuer: &openssl::x509::X509NameRef,
    key: &PKey<Private>,
    signer: &PKey<Private>,
    validity: Validity,
    ca: bool,
) -> Result<X509> {
    let (from, to) = validity.window()?;
    let mut b = X509::builder()?;
    b.set_version(2)?;
    let mut serial = BigNum::new()?;
    serial.rand(127, openssl::bn::MsbOption::MAYBE_ZERO, false)?;
    b.set_serial_number(Asn1Integer::from_bn(&serial)?.as_ref())?;
    b.set_subject_name(subject)?;
    b.set_issuer_name(issuer)?;
    b.set_pubkey(key)?;
    b.set_not_before(Asn1Time::from_unix(from)?.as_ref())?;
    b.set_not_after(Asn1Time::from_unix(to)?.as_ref())?;
    let mut bc = BasicConstraints::new();
    bc.critical();
    if ca {
        bc.ca();
    }
    b.append_extension(bc.build()?)?;
    b.sign(signer, MessageDigest::sha256())?;
    Ok(b.build())
}

/// `data` signed by the CA as clear-text S/MIME (`openssl smime -sign -text`).
fn sign(ca: &X509, key: &PKey<Private>, data: &[u8]) -> Result<Vec<u8>> {
    let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
    let certs = Stack::new()?;
    let p7 = Pkcs7::sign(ca, key, &certs, data, flags)?;
    Ok(p7.to_smime(data, flags)?)
}

/// The governance document: only authenticated participants join; discovery, liveliness and
/// every topic's submessages protected by `p`. Payloads are not protected apart: the
/// submessage protection covers them (docs/SECURITY.md, "Payload protection").
pub fn governance(p: Protection) -> String {
    let k = p.kind();
    let (lo, hi) = DOMAINS;
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>{lo}</min><max>{hi}</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>{k}</discovery_protection_kind>
      <liveliness_protection_kind>{k}</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>{k}</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
    )
}

/// ROS 2's own bookkeeping topics, which every node writes and reads (rmw's graph cache,
/// rosout, parameter events).
const ROS_INFRA: [&str; 3] = ["ros_discovery_info", "rt/rosout", "rt/parameter_events"];

/// (publish, subscribe) topic expressions of a role, as DDS topic names (ROS's `rt/` prefix).
pub fn topics(role: &Role) -> (Vec<String>, Vec<String>) {
    let infra = ROS_INFRA.iter().map(|t| t.to_string());
    let mut publish: Vec<String> = infra.clone().collect();
    let mut subscribe: Vec<String> = infra.collect();
    match role {
        Role::Robot(i) => {
            let own = |t: &str| format!("rt/robot_{i}/{t}");
            publish.extend(["operation", "status", "cmd_vel"].map(own));
            publish.push("rt/genome_offers".into());
            subscribe.push(format!("rt/robot_{i}/*"));
            subscribe.extend(["rt/genome_offers", "rt/clock"].map(String::from));
        }
        Role::Arena => {
            let every = |t: &str| format!("rt/robot_*/{t}");
            publish.extend(["perception", "ir", "events", "neighbours", "offers"].map(every));
            publish.extend(
                [
                    "rt/clock",
                    "rt/tf",
                    "rt/tf_static",
                    "rt/diagnostics",
                    "rt/arena/*",
                ]
                .map(String::from),
            );
            subscribe.push("*".into());
        }
        Role::Tools => subscribe.push("*".into()),
    }
    (publish, subscribe)
}

/// Enclave `name`'s permissions document: its role's topics, everything else denied.
pub fn permissions(name: &str, validity: Validity) -> Result<String> {
    let (from, to) = validity.window()?;
    let (publish, subscribe) = topics(&Role::of(name));
    let list = |ts: &[String]| -> String {
        ts.iter()
            .map(|t| format!("            <topic>{t}</topic>\n"))
            .collect()
    };
    let (lo, hi) = DOMAINS;
    Ok(format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>CN={name}</subject_name>
      <validity>
        <not_before>{nb}</not_before>
        <not_after>{na}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>{lo}</min><max>{hi}</max></id_range>
        </domains>
        <publish>
          <topics>
{p}          </topics>
        </publish>
        <subscribe>
          <topics>
{s}          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        nb = iso8601(from),
        na = iso8601(to),
        p = list(&publish),
        s = list(&subscribe),
    ))
}

/// Unix seconds as `YYYY-MM-DDThh:mm:ss` (UTC), the permissions document's dateTime.
fn iso8601(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn write(path: &Path, data: &[u8]) -> Result<()> {
    std::fs::write(path, data).with_context(|| format!("writing {}", path.display()))
}

/// A private key: readable by its owner only.
fn write_private(path: &Path, data: &[u8]) -> Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
        .with_context(|| format!("writing {}", path.display()))?;
    f.write_all(data)
        .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso8601_is_utc_calendar_time() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00");
        assert_eq!(iso8601(1_798_761_599), "2026-12-31T23:59:59");
        assert_eq!(iso8601(951_782_400), "2000-02-29T00:00:00");
    }

    #[test]
    fn roles_follow_the_enclave_name() {
        assert_eq!(Role::of("/robot_12"), Role::Robot(12));
        assert_eq!(Role::of("/arena"), Role::Arena);
        assert_eq!(Role::of("/tools"), Role::Tools);
        assert_eq!(Role::of("/robot_x"), Role::Tools);
    }

    #[test]
    fn a_robot_publishes_only_its_own_topics_and_the_offers() {
        let (p, s) = topics(&Role::Robot(3));
        assert!(p.contains(&"rt/robot_3/operation".to_string()));
        assert!(p.contains(&"rt/genome_offers".to_string()));
        assert!(
            !p.iter()
                .any(|t| t.contains('*') || t.contains("perception"))
        );
        assert!(!p.iter().any(|t| t.contains("robot_4")));
        assert!(s.contains(&"rt/robot_3/*".to_string()));
        let (p, _) = topics(&Role::Tools);
        assert_eq!(p.len(), ROS_INFRA.len());
    }

    #[test]
    fn a_keystore_has_the_sros2_layout_and_a_verifiable_signature() {
        let d = tempfile::tempdir().unwrap();
        let ks = d.path().join("ks");
        create(&ks, 2, Protection::Encrypt, Validity::default()).unwrap();
        for e in ["robot_0", "robot_1", "arena", "tools"] {
            for f in [
                "cert.pem",
                "key.pem",
                "identity_ca.cert.pem",
                "permissions_ca.cert.pem",
                "governance.p7s",
                "permissions.p7s",
            ] {
                assert!(ks.join("enclaves").join(e).join(f).is_file(), "{e}/{f}");
            }
        }
        let cert =
            X509::from_pem(&std::fs::read(ks.join("enclaves/robot_1/cert.pem")).unwrap()).unwrap();
        let cn = cert
            .subject_name()
            .entries_by_nid(Nid::COMMONNAME)
            .next()
            .unwrap()
            .data()
            .to_string()
            .unwrap();
        assert_eq!(cn, "/robot_1");
        let ca = X509::from_pem(&std::fs::read(ks.join("public/ca.cert.pem")).unwrap()).unwrap();
        assert!(cert.verify(&ca.public_key().unwrap()).unwrap());
        let gov = std::fs::read_to_string(ks.join("enclaves/governance.p7s")).unwrap();
        assert!(gov.contains("ENCRYPT") && gov.contains("multipart/signed"));
        // A second keystore in the same folder is refused; an enclave can be added.
        let e = create(&ks, 2, Protection::Sign, Validity::default()).unwrap_err();
        assert!(e.to_string().contains("not empty"), "{e}");
        enclave(&ks, "/robot_7", Validity::default()).unwrap();
        assert!(ks.join("enclaves/robot_7/permissions.p7s").is_file());
        let e = enclave(&ks, "robot_7", Validity::default()).unwrap_err();
        assert!(e.to_string().contains("not a valid name"), "{e}");
    }
}
