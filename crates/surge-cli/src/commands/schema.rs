//! `surge schema`: the JSON Schema of scenario and sweep files, and the key reference generated
//! from it (`docs/scenarios.md` is this command's `--markdown` output, checked by a test).

use crate::cli::SchemaArgs;
use crate::output::{print, print_json};
use anyhow::Result;
pub use surge_scenario::schema::{markdown, scenario_schema, sweep_schema};

/// `surge schema`.
pub fn schema(a: SchemaArgs) -> Result<()> {
    if a.markdown {
        return print(&markdown()?);
    }
    print_json(&if a.sweep {
        sweep_schema()
    } else {
        scenario_schema()
    })
}
