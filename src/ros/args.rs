//! ROS 2 command-line arguments, which ros2-client does not parse: everything between
//! `--ros-args` and `--` (or the end) is taken out of the argument list before clap sees the
//! rest.
//!
//! ```text
//! node --plain-flag … --ros-args -r __ns:=/robot_3 -r __node:=brain -r genome_offers:=/g
//!                                -p brain.t_mut:=50 --params-file swarm.yaml --log-level warn -- …
//! ```
//!
//! Parameters become configuration layers (dotted keys, as ROS flattens nested parameter
//! tables): first every `--params-file` in order, then every `-p`. A parameters file is the
//! usual ROS 2 YAML, with the entries of `/**`, of the node's name and of its fully qualified
//! name taken:
//!
//! ```yaml
//! /**:
//!   ros__parameters:
//!     robots: 30
//!     brain:
//!       t_mut: 100
//! ```

use anyhow::{Context, Result, anyhow, bail};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Configuration parameters as dotted keys with their values, in order.
pub type Params = Vec<(String, toml::Value)>;

/// What `--ros-args` said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `-r __ns:=…`.
    pub namespace: Option<String>,
    /// `-r __node:=…` (or `__name`).
    pub node_name: Option<String>,
    /// Topic remaps `from:=to`, in order.
    pub remaps: Vec<(String, String)>,
    /// `-p key:=value`, in order (values as written).
    pub params: Vec<(String, String)>,
    /// `--params-file FILE`, in order.
    pub params_files: Vec<PathBuf>,
    /// `--log-level LEVEL` (or `--log-level logger:=LEVEL`, kept whole).
    pub log_level: Option<String>,
    /// `-e/--enclave NAME`: the DDS Security enclave (`crate::ros::security`).
    pub enclave: Option<String>,
}

/// Splits `args` (without the program name) into the plain arguments and the ROS arguments.
/// Several `--ros-args` sections are allowed, each ended by `--` or the end.
pub fn split(args: impl IntoIterator<Item = String>) -> Result<(Vec<String>, RosArgs)> {
    let mut plain = Vec::new();
    let mut ros = RosArgs::default();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        if a != "--ros-args" {
            plain.push(a);
            continue;
        }
        while let Some(r) = it.next() {
            let mut value = |flag: &str| {
                it.next()
                    .ok_or_else(|| anyhow!("--ros-args: {flag} needs a value"))
            };
            match r.as_str() {
                "--" => break,
                "-r" | "--remap" => {
                    let v = value(&r)?;
                    let (from, to) = v.split_once(":=").ok_or_else(|| {
                        anyhow!("--ros-args -r `{v}`: expected from:=to, e.g. __ns:=/robot_3")
                    })?;
                    // `node:__ns:=…` applies to one node; we have one node per process.
                    let from = from.rsplit(':').next().unwrap_or(from);
                    match from {
                        "__ns" => ros.namespace = Some(to.to_string()),
                        "__node" | "__name" => ros.node_name = Some(to.to_string()),
                        _ => ros.remaps.push((from.to_string(), to.to_string())),
                    }
                }
                "-p" | "--param" => {
                    let v = value(&r)?;
                    let (k, val) = v.split_once(":=").ok_or_else(|| {
                        anyhow!("--ros-args -p `{v}`: expected name:=value, e.g. seed:=3")
                    })?;
                    let k = k.rsplit(':').next().unwrap_or(k);
                    ros.params.push((k.to_string(), val.to_string()));
                }
                "--params-file" => ros.params_files.push(PathBuf::from(value(&r)?)),
                "--log-level" => ros.log_level = Some(value(&r)?),
                "-e" | "--enclave" => ros.enclave = Some(value(&r)?),
                "--disable-rosout-logs"
                | "--enable-rosout-logs"
                | "--disable-stdout-logs"
                | "--enable-stdout-logs"
                | "--disable-external-lib-logs" => {}
                other => bail!(
                    "--ros-args: unknown argument `{other}` (known: -r/--remap, -p/--param, \
                     --params-file, --log-level, -e/--enclave)"
                ),
            }
        }
    }
    Ok((plain, ros))
}

impl RosArgs {
    /// The configuration parameters: every parameters file (entries for `/**`, `node` or
    /// `fqn`), then `-p`, as dotted keys with TOML values. Keys in `skip` (node-level
    /// parameters such as `robot`) are returned apart.
    pub fn parameters(
        &self,
        node: &str,
        fqn: &str,
        skip: &[&str],
    ) -> Result<(Params, BTreeMap<String, toml::Value>)> {
        let mut all = Vec::new();
        for f in &self.params_files {
            let text = std::fs::read_to_string(f)
                .with_context(|| format!("reading parameters file {}", f.display()))?;
            all.extend(
                yaml_parameters(&text, node, fqn)
                    .with_context(|| format!("parameters file {}", f.display()))?,
            );
        }
        for (k, v) in &self.params {
            all.push((k.clone(), crate::swarm::config::parse_value(v)));
        }
        let mut apart = BTreeMap::new();
        let mut layers = Vec::new();
        for (k, v) in all {
            if skip.contains(&k.as_str()) {
                apart.insert(k, v);
            } else if !IGNORED.contains(&k.as_str()) {
                layers.push((k, v));
            }
        }
        Ok((layers, apart))
    }

    /// The remapped name of topic `name` (as the code writes it).
    pub fn remap<'a>(&'a self, name: &'a str) -> &'a str {
        self.remaps
            .iter()
            .rev()
            .find(|(from, _)| from == name)
            .map_or(name, |(_, to)| to.as_str())
    }
}

/// Parameters every ROS 2 node is given by launch tools; they mean nothing here.
const IGNORED: &[&str] = &["use_sim_time", "start_type_description_service"];

/// The parameters of a ROS 2 parameters file that apply to node `node` (fully qualified `fqn`),
/// flattened to dotted keys.
pub fn yaml_parameters(text: &str, node: &str, fqn: &str) -> Result<Params> {
    let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).context("not YAML")?;
    let top = doc
        .as_mapping()
        .ok_or_else(|| anyhow!("expected a mapping of node names to `ros__parameters`"))?;
    let mut out = Vec::new();
    let fqn_bare = fqn.trim_start_matches('/');
    for (name, body) in top {
        let name = name
            .as_str()
            .ok_or_else(|| anyhow!("node names must be strings"))?;
        let applies = matches!(name, "/**" | "**")
            || name == node
            || name.trim_start_matches('/') == fqn_bare
            || name.strip_prefix("/**/") == Some(node);
        if !applies {
            continue;
        }
        let params = body
            .get("ros__parameters")
            .ok_or_else(|| anyhow!("`{name}` has no `ros__parameters`"))?;
        flatten("", params, &mut out)?;
    }
    Ok(out)
}

fn flatten(
    prefix: &str,
    v: &serde_yaml_ng::Value,
    out: &mut Vec<(String, toml::Value)>,
) -> Result<()> {
    use serde_yaml_ng::Value as Y;
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Y::Mapping(m) => {
            for (k, v) in m {
                let k = k
                    .as_str()
                    .ok_or_else(|| anyhow!("parameter names must be strings (under `{prefix}`)"))?;
                flatten(&key(k), v, out)?;
            }
        }
        other => out.push((prefix.to_string(), toml_of(prefix, other)?)),
    }
    Ok(())
}

fn toml_of(name: &str, v: &serde_yaml_ng::Value) -> Result<toml::Value> {
    use serde_yaml_ng::Value as Y;
    Ok(match v {
        Y::Bool(b) => toml::Value::Boolean(*b),
        Y::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => toml::Value::Integer(i),
            (None, Some(f)) => toml::Value::Float(f),
            _ => bail!("parameter {name}: {n} is out of range"),
        },
        Y::String(s) => toml::Value::String(s.clone()),
        Y::Sequence(items) => toml::Value::Array(
            items
                .iter()
                .map(|x| toml_of(name, x))
                .collect::<Result<_>>()?,
        ),
        Y::Null => bail!("parameter {name} has no value"),
        Y::Mapping(_) | Y::Tagged(_) => bail!("parameter {name}: unsupported YAML value"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn ros_args_are_taken_out_and_parsed() {
        let (plain, ros) = split(strings(
            "--robot 3 --ros-args -r __ns:=/robot_3 -r robot_node:__node:=brain -r genome_offers:=/g \
             -p brain.t_mut:=50 -p seed:=7 --params-file a.yaml --log-level warn -- --quiet",
        ))
        .unwrap();
        assert_eq!(plain, strings("--robot 3 --quiet"));
        assert_eq!(ros.namespace.as_deref(), Some("/robot_3"));
        assert_eq!(ros.node_name.as_deref(), Some("brain"));
        assert_eq!(ros.remap("genome_offers"), "/g");
        assert_eq!(ros.remap("perception"), "perception");
        assert_eq!(
            ros.params,
            vec![
                ("brain.t_mut".into(), "50".into()),
                ("seed".into(), "7".into())
            ]
        );
        assert_eq!(ros.params_files, vec![PathBuf::from("a.yaml")]);
        assert_eq!(ros.log_level.as_deref(), Some("warn"));
    }

    #[test]
    fn bad_ros_args_say_what_was_expected() {
        let e = split(strings("--ros-args -p seed=7"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected name:=value"), "{e}");
        let e = split(strings("--ros-args --frobnicate"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown argument `--frobnicate`"), "{e}");
        let e = split(strings("--ros-args -r")).unwrap_err().to_string();
        assert!(e.contains("-r needs a value"), "{e}");
    }

    #[test]
    fn parameters_files_apply_to_the_right_nodes_and_flatten() {
        let yaml = "\
/**:
  ros__parameters:
    robots: 8
    brain:
      t_mut: 20
      translator_mutation: {epsilon: 0.0005}
/robot_3/robot_node:
  ros__parameters:
    robot: 3
arena_node:
  ros__parameters:
    cycles: 99
";
        let p = yaml_parameters(yaml, "robot_node", "/robot_3/robot_node").unwrap();
        let keys: Vec<&str> = p.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "robots",
                "brain.t_mut",
                "brain.translator_mutation.epsilon",
                "robot"
            ]
        );
        assert_eq!(p[2].1, toml::Value::Float(0.0005));
        let a = yaml_parameters(yaml, "arena_node", "/arena_node").unwrap();
        assert_eq!(
            a.last().unwrap(),
            &("cycles".to_string(), toml::Value::Integer(99))
        );
        assert!(yaml_parameters("- 1\n- 2\n", "n", "/n").is_err());
    }

    #[test]
    fn the_shipped_params_file_is_a_valid_run_configuration() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/params.yaml");
        let text = std::fs::read_to_string(path).unwrap();
        for (node, fqn) in [
            ("robot_node", "/robot_7/robot_node"),
            ("arena_node", "/arena_node"),
        ] {
            let params = yaml_parameters(&text, node, fqn).unwrap();
            assert!(params.len() > 10, "{node}: {params:?}");
            let cfg = crate::swarm::config::Layers {
                params,
                ..Default::default()
            }
            .build()
            .unwrap();
            // The file restates the defaults.
            assert_eq!(cfg, crate::swarm::config::RunConfig::default(), "{node}");
        }
    }

    #[test]
    fn parameters_become_config_layers() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let f = dir.join("p.yaml");
        std::fs::write(
            &f,
            "/**:\n  ros__parameters:\n    seed: 5\n    use_sim_time: true\n    robot: 2\n",
        )
        .unwrap();
        let (_, ros) = split(strings(&format!(
            "--ros-args --params-file {} -p seed:=9 -p brain.mode:=fixed",
            f.display()
        )))
        .unwrap();
        let (layers, apart) = ros
            .parameters("robot_node", "/robot_2/robot_node", &["robot"])
            .unwrap();
        assert_eq!(apart["robot"], toml::Value::Integer(2));
        let cfg = crate::swarm::config::Layers {
            params: layers,
            ..Default::default()
        }
        .build()
        .unwrap();
        assert_eq!(cfg.seed, 9, "-p comes after the file");
        assert_eq!(cfg.brain.mode, robot_node::Mode::Fixed);
    }
}
