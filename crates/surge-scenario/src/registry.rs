//! A registry of parts of your own by name (controllers, fault monitors, plants), for scenario
//! files: each kind of part keeps one, its factories looked up by the name a file gives.

use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::sync::RwLock;

/// Factories of one kind of part (`what`: `controller`, `monitor`, `plant`) by name.
pub(crate) struct Registry<F: Copy> {
    what: &'static str,
    factories: RwLock<BTreeMap<String, F>>,
}

impl<F: Copy> Registry<F> {
    pub const fn new(what: &'static str) -> Self {
        Registry {
            what,
            factories: RwLock::new(BTreeMap::new()),
        }
    }

    /// Register `factory` under `name`. Refused: one of the `built_in` kinds' names, a name
    /// already registered, an empty one.
    pub fn register(&self, name: &str, factory: F, built_in: &[&str]) -> Result<()> {
        let what = self.what;
        if name.trim().is_empty() {
            bail!("a registered {what} needs a name");
        }
        if built_in.contains(&name) {
            bail!("'{name}' is a built-in {what} kind: register yours under another name");
        }
        let mut r = self
            .factories
            .write()
            .map_err(|_| anyhow::anyhow!("the {what} registry is poisoned"))?;
        if r.contains_key(name) {
            bail!("a {what} is already registered as '{name}'");
        }
        r.insert(name.to_string(), factory);
        Ok(())
    }

    /// The registered names, sorted.
    pub fn names(&self) -> Vec<String> {
        self.factories
            .read()
            .map(|r| r.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// The factory registered as `name`, or why there is none (with the names that are).
    pub fn get(&self, name: &str) -> Result<F> {
        let what = self.what;
        let found = self
            .factories
            .read()
            .map_err(|_| anyhow::anyhow!("the {what} registry is poisoned"))?
            .get(name)
            .copied();
        if let Some(f) = found {
            return Ok(f);
        }
        let known = self.names();
        bail!(
            "no {what} is registered as '{name}' ({}); register yours with surge_scenario::register_{what}",
            if known.is_empty() {
                "none are".to_string()
            } else {
                format!("registered: {}", known.join(", "))
            }
        )
    }
}
