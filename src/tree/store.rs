//! The forest store (seed 000: "a database of simulated 'flights' - a
//! 'forest' of situational trees"): one SQLite file per forest that other
//! tools can query.
//!
//! Why SQLite and one transaction per branch: a run killed part-way loses at
//! most the branches in flight, never a half-written one, and `--resume`
//! asks the store which branches are finished and grows only the rest.
//!
//! Tables (queryable columns plus the whole record as JSON):
//!
//! ```text
//! meta(key, value)                                   tool version, forest file
//! trees(tree, name, case_path, hypothesis, definition, factors, n_branches)
//! branches(tree, branch, status, reason, category, factors, min_height_agl_m,
//!          max_alpha_deg, max_abs_bank_deg, min_ias_km_h, min_nz_g, max_nz_g,
//!          max_energy_height_m, simulated_s, wall_s, record)
//! flights(tree, branch, csv)                          only with --flights
//! ```
//!
//! `category` is the code of seed 000 Table 1 ("I", "II-a", …) or NULL for
//! grey (uncertain, e.g. a diverged branch); `record` is the
//! [`BranchRecord`] as JSON (spectra run-length encoded, event times).

use super::forest::TreePlan;
use super::grow::BranchRecord;
use rusqlite::{Connection, OptionalExtension, params};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Errors of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {source}")]
    Sqlite {
        path: PathBuf,
        source: rusqlite::Error,
    },
    #[error("{path}: {message}")]
    Content { path: PathBuf, message: String },
}

/// An open forest store.
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trees (
    tree TEXT PRIMARY KEY, name TEXT NOT NULL, case_path TEXT NOT NULL,
    hypothesis TEXT NOT NULL, definition TEXT NOT NULL, factors TEXT NOT NULL,
    n_branches INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS branches (
    tree TEXT NOT NULL, branch INTEGER NOT NULL, status TEXT NOT NULL, reason TEXT,
    category TEXT, factors TEXT NOT NULL,
    min_height_agl_m REAL, max_alpha_deg REAL, max_abs_bank_deg REAL, min_ias_km_h REAL,
    min_nz_g REAL, max_nz_g REAL, max_energy_height_m REAL,
    simulated_s REAL NOT NULL, wall_s REAL NOT NULL, record TEXT NOT NULL,
    PRIMARY KEY (tree, branch));
CREATE TABLE IF NOT EXISTS flights (
    tree TEXT NOT NULL, branch INTEGER NOT NULL, csv TEXT NOT NULL,
    PRIMARY KEY (tree, branch));
";

impl Store {
    /// Opens (creating if needed) the store at `path`.
    pub fn open(path: &Path) -> Result<Store, StoreError> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir).map_err(|e| StoreError::Content {
                path: path.to_path_buf(),
                message: format!("cannot create folder: {e}"),
            })?;
        }
        let conn = Connection::open(path).map_err(|source| StoreError::Sqlite {
            path: path.to_path_buf(),
            source,
        })?;
        let store = Store {
            conn,
            path: path.to_path_buf(),
        };
        store
            .conn
            .execute_batch(&format!(
                "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; {SCHEMA}"
            ))
            .map_err(|e| store.sql(e))?;
        store
            .conn
            .execute(
                "INSERT OR REPLACE INTO meta (key, value) VALUES ('tool', ?1)",
                params![format!("recon {}", env!("CARGO_PKG_VERSION"))],
            )
            .map_err(|e| store.sql(e))?;
        Ok(store)
    }

    fn sql(&self, source: rusqlite::Error) -> StoreError {
        StoreError::Sqlite {
            path: self.path.clone(),
            source,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Registers a tree. If the store already holds it, its definition must
    /// be the same (else resuming would mix two different trees).
    pub fn register_tree(&self, plan: &TreePlan) -> Result<(), StoreError> {
        let definition = plan.definition();
        let old: Option<String> = self
            .conn
            .query_row(
                "SELECT definition FROM trees WHERE tree = ?1",
                params![plan.id],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.sql(e))?;
        match old {
            Some(d) if d == definition => Ok(()),
            Some(_) => Err(StoreError::Content {
                path: self.path.clone(),
                message: format!(
                    "tree {} was grown from a different definition; use a new store or --fresh",
                    plan.id
                ),
            }),
            None => {
                let factors: Vec<String> = plan.factors.iter().map(|f| f.id.clone()).collect();
                self.conn
                    .execute(
                        "INSERT INTO trees (tree, name, case_path, hypothesis, definition, factors, n_branches)
                         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                        params![
                            plan.id,
                            plan.name,
                            plan.case_path.display().to_string(),
                            plan.hypothesis_text,
                            definition,
                            factors.join(","),
                            plan.branch_count() as i64
                        ],
                    )
                    .map_err(|e| self.sql(e))?;
                Ok(())
            }
        }
    }

    /// Branch ids of `tree` already stored.
    pub fn finished(&self, tree: &str) -> Result<BTreeSet<usize>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT branch FROM branches WHERE tree = ?1")
            .map_err(|e| self.sql(e))?;
        let rows = stmt
            .query_map(params![tree], |r| r.get::<_, i64>(0))
            .map_err(|e| self.sql(e))?;
        let mut out = BTreeSet::new();
        for r in rows {
            out.insert(r.map_err(|e| self.sql(e))? as usize);
        }
        Ok(out)
    }

    /// Stores one branch in its own transaction.
    pub fn put(&mut self, record: &BranchRecord) -> Result<(), StoreError> {
        let json = serde_json::to_string(&BranchRecord {
            flight_csv: None,
            ..record.clone()
        })
        .map_err(|e| StoreError::Content {
            path: self.path.clone(),
            message: format!("cannot encode branch: {e}"),
        })?;
        let factors = record
            .factors
            .iter()
            .map(|f| format!("{}={}", f.factor, f.value))
            .collect::<Vec<_>>()
            .join(",");
        let m = &record.metrics;
        let path = self.path.clone();
        let sql = |source| StoreError::Sqlite {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
        tx.execute(
            "INSERT OR REPLACE INTO branches (tree, branch, status, reason, category, factors,
                min_height_agl_m, max_alpha_deg, max_abs_bank_deg, min_ias_km_h, min_nz_g, max_nz_g,
                max_energy_height_m, simulated_s, wall_s, record)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)",
            params![
                record.tree,
                record.branch as i64,
                record.status.as_str(),
                record.reason,
                record.category.map(|c| c.code()),
                factors,
                m.min_height_agl_m,
                m.max_alpha_deg,
                m.max_abs_bank_deg,
                m.min_ias_km_h,
                m.min_nz_g,
                m.max_nz_g,
                m.max_energy_height_m,
                record.simulated_s,
                record.wall_s,
                json
            ],
        )
        .map_err(sql)?;
        if let Some(csv) = &record.flight_csv {
            tx.execute(
                "INSERT OR REPLACE INTO flights (tree, branch, csv) VALUES (?1, ?2, ?3)",
                params![record.tree, record.branch as i64, csv],
            )
            .map_err(sql)?;
        }
        tx.commit().map_err(sql)
    }

    /// All stored branches of `tree`, sorted by branch id.
    pub fn branches(&self, tree: &str) -> Result<Vec<BranchRecord>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT record FROM branches WHERE tree = ?1 ORDER BY branch")
            .map_err(|e| self.sql(e))?;
        let rows = stmt
            .query_map(params![tree], |r| r.get::<_, String>(0))
            .map_err(|e| self.sql(e))?;
        let mut out = Vec::new();
        for r in rows {
            let text = r.map_err(|e| self.sql(e))?;
            out.push(
                serde_json::from_str(&text).map_err(|e| StoreError::Content {
                    path: self.path.clone(),
                    message: format!("tree {tree}: bad branch record: {e}"),
                })?,
            );
        }
        Ok(out)
    }

    /// The stored flight of a branch (CSV), if any.
    pub fn flight(&self, tree: &str, branch: usize) -> Result<Option<String>, StoreError> {
        self.conn
            .query_row(
                "SELECT csv FROM flights WHERE tree = ?1 AND branch = ?2",
                params![tree, branch as i64],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.sql(e))
    }
}
