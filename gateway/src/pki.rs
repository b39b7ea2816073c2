//! The fleet's certificates: a certificate authority kept in the gateway's data directory, the
//! certificates it issues (a vehicle's common name is its id, a gateway's `gateway.NAME`) and the
//! fleet list the router's access control is built from. Files in, files out; never a socket.
//!
//! Layout of `DATA_DIR/pki/` (docs/security.md): `ca.pem` (the fleet's CA certificate, public),
//! `ca.key` (its private key, 0600, only on the issuing gateway), `gateway.pem`/`gateway.key`
//! (this gateway's own certificate, server and client), `fleet.json` (every vehicle and gateway
//! admitted), `issued/<name>/` (bundles to copy to a vehicle or another gateway), `sim/<id>/`
//! (the `--sim` vehicles' own certificates).

use std::collections::BTreeSet;
use std::net::IpAddr;
use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    KeyPair, KeyUsagePurpose, SanType,
};
use serde::{Deserialize, Serialize};

/// The PKI's directory under the data directory.
pub const PKI_DIR: &str = "pki";
/// The CA certificate, in `pki/` and in every bundle.
pub const CA_CERT: &str = "ca.pem";
/// The CA's private key.
pub const CA_KEY: &str = "ca.key";
/// This gateway's certificate and key.
pub const GATEWAY_CERT: &str = "gateway.pem";
pub const GATEWAY_KEY: &str = "gateway.key";
/// A vehicle bundle's certificate and key.
pub const VEHICLE_CERT: &str = "vehicle.pem";
pub const VEHICLE_KEY: &str = "vehicle.key";
/// The fleet admitted by the router.
pub const FLEET_FILE: &str = "fleet.json";
/// Prefix of a gateway's common name; a vehicle id cannot contain '.', so the two never meet.
pub const GATEWAY_CN_PREFIX: &str = "gateway.";
/// How long an issued certificate is valid, days (re-issue before; a vehicle's expiry is a
/// planned maintenance item, not a surprise at sea).
pub const VALIDITY_DAYS: i64 = 2 * 365;
/// How long the CA is valid, days.
pub const CA_VALIDITY_DAYS: i64 = 10 * 365;

/// What went wrong with the fleet's certificates.
#[derive(Debug, thiserror::Error)]
pub enum PkiError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{what}: {source}")]
    Cert { what: String, source: rcgen::Error },
    #[error("{path}: not a fleet list: {problem}")]
    Fleet { path: String, problem: String },
    #[error("bad {role} name {name:?}: {problem}")]
    Name {
        role: &'static str,
        name: String,
        problem: String,
    },
    #[error(
        "{0}: no CA key here; issue certificates on the gateway that holds the fleet's CA \
         (docs/security.md)"
    )]
    NoAuthority(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PkiError + '_ {
    move |source| PkiError::Io {
        path: path.display().to_string(),
        source,
    }
}

fn cert_err(what: impl Into<String>) -> impl FnOnce(rcgen::Error) -> PkiError {
    let what = what.into();
    move |source| PkiError::Cert { what, source }
}

/// Who a certificate is for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Identity {
    /// A vehicle, by its id.
    Vehicle(String),
    /// A gateway, by its name.
    Gateway(String),
}

impl Identity {
    /// A vehicle identity; the id must be a valid vehicle id.
    pub fn vehicle(id: &str) -> Result<Self, PkiError> {
        protocol::keys::validate_vehicle_id(id).map_err(|e| PkiError::Name {
            role: "vehicle",
            name: id.to_string(),
            problem: e.to_string(),
        })?;
        Ok(Identity::Vehicle(id.to_string()))
    }

    /// A gateway identity; the name follows the vehicle id's rules.
    pub fn gateway(name: &str) -> Result<Self, PkiError> {
        protocol::keys::validate_vehicle_id(name).map_err(|e| PkiError::Name {
            role: "gateway",
            name: name.to_string(),
            problem: e.to_string(),
        })?;
        Ok(Identity::Gateway(name.to_string()))
    }

    /// The certificate's common name, which the router's access control matches.
    pub fn common_name(&self) -> String {
        match self {
            Identity::Vehicle(id) => id.clone(),
            Identity::Gateway(name) => format!("{GATEWAY_CN_PREFIX}{name}"),
        }
    }
}

/// A certificate and its private key, PEM.
#[derive(Debug, Clone)]
pub struct Issued {
    pub cert_pem: String,
    pub key_pem: String,
}

/// The fleet's certificate authority.
pub struct Authority {
    params: CertificateParams,
    key: KeyPair,
    cert_pem: String,
}

fn validity(params: &mut CertificateParams, days: i64) {
    let now = time::OffsetDateTime::now_utc();
    // A day of slack for clocks that lag (a vehicle's clock before its first GPS fix).
    params.not_before = now - time::Duration::days(1);
    params.not_after = now + time::Duration::days(days);
}

impl Authority {
    /// A new CA.
    pub fn create() -> Result<Self, PkiError> {
        let key = KeyPair::generate().map_err(cert_err("CA key"))?;
        let mut params = CertificateParams::default();
        let mut dn = DistinguishedName::new();
        dn.push(DnType::CommonName, "Kelpie fleet CA");
        params.distinguished_name = dn;
        params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
        params.key_usages = vec![
            KeyUsagePurpose::KeyCertSign,
            KeyUsagePurpose::CrlSign,
            KeyUsagePurpose::DigitalSignature,
        ];
        validity(&mut params, CA_VALIDITY_DAYS);
        let cert = params
            .clone()
            .self_signed(&key)
            .map_err(cert_err("CA certificate"))?;
        Ok(Self {
            cert_pem: cert.pem(),
            params,
            key,
        })
    }

    /// The CA of `pki_dir` (its `ca.pem` and `ca.key`).
    pub fn load(pki_dir: &Path) -> Result<Self, PkiError> {
        let key_path = pki_dir.join(CA_KEY);
        if !key_path.exists() {
            return Err(PkiError::NoAuthority(pki_dir.display().to_string()));
        }
        let cert_path = pki_dir.join(CA_CERT);
        let cert_pem = std::fs::read_to_string(&cert_path).map_err(io(&cert_path))?;
        let key_pem = std::fs::read_to_string(&key_path).map_err(io(&key_path))?;
        let key = KeyPair::from_pem(&key_pem).map_err(cert_err(key_path.display().to_string()))?;
        let params = CertificateParams::from_ca_cert_pem(&cert_pem)
            .map_err(cert_err(cert_path.display().to_string()))?;
        Ok(Self {
            params,
            key,
            cert_pem,
        })
    }

    /// Write the CA into `pki_dir` (key mode 0600).
    pub fn save(&self, pki_dir: &Path) -> Result<(), PkiError> {
        write_file(&pki_dir.join(CA_CERT), &self.cert_pem, false)?;
        write_file(&pki_dir.join(CA_KEY), &self.key.serialize_pem(), true)
    }

    /// The CA certificate, PEM.
    pub fn cert_pem(&self) -> &str {
        &self.cert_pem
    }

    /// A certificate for `who`, valid for TLS server and client use, naming `hosts` (DNS names
    /// or IP addresses) as where it may serve.
    pub fn issue(&self, who: &Identity, hosts: &[String]) -> Result<Issued, PkiError> {
        let cn = who.common_name();
        let key = KeyPair::generate().map_err(cert_err(format!("key for {cn}")))?;
        let mut params = CertificateParams::default();
        let mut dn = DistinguishedName::new();
        dn.push(DnType::CommonName, cn.clone());
        params.distinguished_name = dn;
        params.is_ca = IsCa::ExplicitNoCa;
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        let mut sans = BTreeSet::new();
        sans.insert(cn.clone());
        sans.extend(hosts.iter().cloned());
        for host in sans {
            let san = match host.parse::<IpAddr>() {
                Ok(ip) => SanType::IpAddress(ip),
                Err(_) => SanType::DnsName(
                    host.clone()
                        .try_into()
                        .map_err(cert_err(format!("host name {host:?}")))?,
                ),
            };
            params.subject_alt_names.push(san);
        }
        validity(&mut params, VALIDITY_DAYS);
        let issuer = self
            .params
            .clone()
            .self_signed(&self.key)
            .map_err(cert_err("CA"))?;
        let cert = params
            .signed_by(&key, &issuer, &self.key)
            .map_err(cert_err(format!("certificate for {cn}")))?;
        Ok(Issued {
            cert_pem: cert.pem(),
            key_pem: key.serialize_pem(),
        })
    }
}

/// The vehicles and gateways the router admits (`fleet.json`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FleetList {
    pub vehicles: BTreeSet<String>,
    pub gateways: BTreeSet<String>,
}

impl FleetList {
    /// The list in `pki_dir`, empty when there is none yet.
    pub fn load(pki_dir: &Path) -> Result<Self, PkiError> {
        let path = pki_dir.join(FLEET_FILE);
        if !path.exists() {
            return Ok(Self::default());
        }
        let text = std::fs::read_to_string(&path).map_err(io(&path))?;
        let list: FleetList = serde_json::from_str(&text).map_err(|e| PkiError::Fleet {
            path: path.display().to_string(),
            problem: e.to_string(),
        })?;
        for id in &list.vehicles {
            Identity::vehicle(id)?;
        }
        for name in &list.gateways {
            Identity::gateway(name)?;
        }
        Ok(list)
    }

    /// Write the list into `pki_dir`.
    pub fn save(&self, pki_dir: &Path) -> Result<(), PkiError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| PkiError::Fleet {
            path: pki_dir.join(FLEET_FILE).display().to_string(),
            problem: e.to_string(),
        })?;
        write_file(&pki_dir.join(FLEET_FILE), &text, false)
    }

    /// Admit `who`.
    pub fn admit(&mut self, who: &Identity) {
        match who {
            Identity::Vehicle(id) => self.vehicles.insert(id.clone()),
            Identity::Gateway(name) => self.gateways.insert(name.clone()),
        };
    }
}

/// Write `text` to `path` atomically enough (a temporary file renamed), mode 0600 for secrets.
fn write_file(path: &Path, text: &str, secret: bool) -> Result<(), PkiError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let tmp = path.with_extension("tmp");
    {
        use std::io::Write;
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create(true).truncate(true);
        #[cfg(unix)]
        if secret {
            use std::os::unix::fs::OpenOptionsExt;
            options.mode(0o600);
        }
        let mut file = options.open(&tmp).map_err(io(&tmp))?;
        file.write_all(text.as_bytes()).map_err(io(&tmp))?;
        file.sync_all().map_err(io(&tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// What the router needs from the PKI: the files of its TLS configuration and the fleet.
#[derive(Debug, Clone)]
pub struct GatewayPki {
    pub dir: PathBuf,
    pub ca_cert: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
    pub fleet: FleetList,
}

/// The PKI of the gateway `name` in `data_dir`, created on first start: a CA, this gateway's
/// certificate for `hosts` (plus localhost and 127.0.0.1), and a fleet list naming it. A data
/// directory set up for a second gateway (its bundle, no CA key) is used as it is.
pub fn ensure(data_dir: &Path, name: &str, hosts: &[String]) -> Result<GatewayPki, PkiError> {
    let dir = data_dir.join(PKI_DIR);
    let me = Identity::gateway(name)?;
    let cert = dir.join(GATEWAY_CERT);
    let key = dir.join(GATEWAY_KEY);
    let mut fleet = FleetList::load(&dir)?;
    if !dir.join(CA_CERT).exists() {
        Authority::create()?.save(&dir)?;
    }
    if !cert.exists() || !key.exists() {
        let ca = Authority::load(&dir)?;
        let mut all_hosts = vec!["localhost".to_string(), "127.0.0.1".to_string()];
        all_hosts.extend(hosts.iter().cloned());
        let issued = ca.issue(&me, &all_hosts)?;
        write_file(&cert, &issued.cert_pem, false)?;
        write_file(&key, &issued.key_pem, true)?;
    }
    if !fleet.gateways.contains(name) {
        fleet.admit(&me);
        fleet.save(&dir)?;
    }
    Ok(GatewayPki {
        ca_cert: dir.join(CA_CERT),
        cert,
        key,
        fleet,
        dir,
    })
}

/// Files of a vehicle's bundle.
#[derive(Debug, Clone)]
pub struct VehicleFiles {
    pub dir: PathBuf,
    pub ca_cert: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
}

/// Write a vehicle bundle (`ca.pem`, `vehicle.pem`, `vehicle.key`) into `out`.
pub fn write_vehicle_bundle(
    out: &Path,
    ca_pem: &str,
    issued: &Issued,
) -> Result<VehicleFiles, PkiError> {
    let files = VehicleFiles {
        dir: out.to_path_buf(),
        ca_cert: out.join(CA_CERT),
        cert: out.join(VEHICLE_CERT),
        key: out.join(VEHICLE_KEY),
    };
    write_file(&files.ca_cert, ca_pem, false)?;
    write_file(&files.cert, &issued.cert_pem, false)?;
    write_file(&files.key, &issued.key_pem, true)?;
    Ok(files)
}

/// Admit vehicle `id` to the fleet of `data_dir` (whose gateway holds the CA) and write its
/// bundle into `out` (default `pki/issued/<id>/`). The running router admits it from its next
/// start on.
pub fn issue_vehicle(
    data_dir: &Path,
    id: &str,
    out: Option<&Path>,
) -> Result<VehicleFiles, PkiError> {
    let dir = data_dir.join(PKI_DIR);
    let who = Identity::vehicle(id)?;
    let ca = Authority::load(&dir)?;
    let issued = ca.issue(&who, &[])?;
    let out = out.map_or_else(|| dir.join("issued").join(id), Path::to_path_buf);
    let files = write_vehicle_bundle(&out, ca.cert_pem(), &issued)?;
    let mut fleet = FleetList::load(&dir)?;
    fleet.admit(&who);
    fleet.save(&dir)?;
    Ok(files)
}

/// Admit gateway `name` to the fleet of `data_dir` and write its `pki/` into `out` (the CA
/// certificate, its own certificate for `hosts`, the fleet list; no CA key), ready to be the
/// `pki/` of the new gateway's data directory.
pub fn issue_gateway(
    data_dir: &Path,
    name: &str,
    hosts: &[String],
    out: &Path,
) -> Result<(), PkiError> {
    let dir = data_dir.join(PKI_DIR);
    let who = Identity::gateway(name)?;
    let ca = Authority::load(&dir)?;
    let mut all_hosts = vec!["localhost".to_string(), "127.0.0.1".to_string()];
    all_hosts.extend(hosts.iter().cloned());
    let issued = ca.issue(&who, &all_hosts)?;
    let mut fleet = FleetList::load(&dir)?;
    fleet.admit(&who);
    fleet.save(&dir)?;
    write_file(&out.join(CA_CERT), ca.cert_pem(), false)?;
    write_file(&out.join(GATEWAY_CERT), &issued.cert_pem, false)?;
    write_file(&out.join(GATEWAY_KEY), &issued.key_pem, true)?;
    fleet.save(out)
}

/// Certificates for the `--sim` vehicles, issued at every start into `pki/sim/<id>/`; they are
/// in the router's fleet for that run only.
pub fn issue_sim_vehicle(pki: &GatewayPki, id: &str) -> Result<VehicleFiles, PkiError> {
    let who = Identity::vehicle(id)?;
    let ca = Authority::load(&pki.dir)?;
    let issued = ca.issue(&who, &[])?;
    write_vehicle_bundle(&pki.dir.join("sim").join(id), ca.cert_pem(), &issued)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(label: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("kelpie-pki-{label}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn first_start_creates_a_ca_and_the_gateway_in_its_fleet_and_keeps_them() {
        let data = temp("first");
        let pki = ensure(&data, "shore", &[]).expect("pki");
        assert!(pki.fleet.gateways.contains("shore"));
        let ca = std::fs::read_to_string(&pki.ca_cert).expect("ca");
        let again = ensure(&data, "shore", &[]).expect("again");
        assert_eq!(std::fs::read_to_string(&again.ca_cert).expect("ca"), ca);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(pki.dir.join(CA_KEY))
                .expect("key")
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let _ = std::fs::remove_dir_all(&data);
    }

    #[test]
    fn issuing_a_vehicle_admits_it_and_a_bad_id_is_refused_by_name() {
        let data = temp("vehicle");
        ensure(&data, "shore", &[]).expect("pki");
        let files = issue_vehicle(&data, "sam-1", None).expect("issue");
        assert!(files.cert.exists() && files.key.exists() && files.ca_cert.exists());
        let fleet = FleetList::load(&data.join(PKI_DIR)).expect("fleet");
        assert!(fleet.vehicles.contains("sam-1"));
        let err = issue_vehicle(&data, "gateway.shore", None).expect_err("dot");
        assert!(err.to_string().contains("gateway.shore"), "{err}");
        let _ = std::fs::remove_dir_all(&data);
    }

    #[test]
    fn a_gateway_without_the_ca_key_cannot_issue() {
        let data = temp("second");
        ensure(&data, "shore", &[]).expect("pki");
        let second = temp("second-gw");
        issue_gateway(&data, "shore-2", &[], &second.join(PKI_DIR)).expect("gateway");
        assert!(!second.join(PKI_DIR).join(CA_KEY).exists());
        let pki = ensure(&second, "shore-2", &[]).expect("second gateway's pki");
        assert!(pki.fleet.gateways.contains("shore") && pki.fleet.gateways.contains("shore-2"));
        let err = issue_vehicle(&second, "sam-1", None).expect_err("no CA key");
        assert!(matches!(err, PkiError::NoAuthority(_)), "{err}");
        let _ = std::fs::remove_dir_all(&data);
        let _ = std::fs::remove_dir_all(&second);
    }
}
