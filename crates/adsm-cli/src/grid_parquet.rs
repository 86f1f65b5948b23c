//! Parquet files of `adsm grid`: one row per point, the columns of
//! [`adsm_core::grid::COLUMNS`]; the grid's manifest (and, in a chain's file, its chain
//! and shard) in the schema metadata. The Python package writes the same schema with
//! pyarrow (`adsm.GridResult.to_parquet`).

use adsm_core::grid::{GridManifest, GridRow, Shard, COLUMNS};
use adsm_core::io::write_atomic;
use adsm_core::summary::{Summary, Value};
use anyhow::{anyhow, bail, Context};
use arrow_array::builder::{Float64Builder, ListBuilder};
use arrow_array::{Array, ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Schema metadata key of the manifest (JSON).
pub const META_GRID: &str = "adsm.grid";
/// Schema metadata key of a chain file's chain and shard (JSON).
pub const META_PART: &str = "adsm.part";

fn data_type(name: &str) -> (DataType, bool) {
    match name {
        "point" | "chain" | "iterations" | "total_iterations" | "n_peaks" => {
            (DataType::Int64, false)
        }
        "status" | "start" | "model" => (DataType::Utf8, false),
        "r" | "rmse" => (DataType::Float64, true),
        "vgrf_101" => (
            DataType::List(Arc::new(Field::new("item", DataType::Float64, true))),
            false,
        ),
        _ => (DataType::Float64, false),
    }
}

/// The table's schema, with `metadata`.
pub fn schema(metadata: HashMap<String, String>) -> SchemaRef {
    let fields: Vec<Field> = COLUMNS
        .iter()
        .map(|&n| {
            let (t, nullable) = data_type(n);
            Field::new(n, t, nullable)
        })
        .collect();
    Arc::new(Schema::new(fields).with_metadata(metadata))
}

/// `rows` as one record batch of [`schema`].
pub fn batch(rows: &[GridRow], schema: SchemaRef) -> anyhow::Result<RecordBatch> {
    let int = |f: fn(&GridRow) -> usize| -> ArrayRef {
        Arc::new(Int64Array::from_iter_values(
            rows.iter().map(|r| f(r) as i64),
        ))
    };
    let float = |f: fn(&GridRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(f)))
    };
    let opt = |f: fn(&GridRow) -> Option<f64>| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<Float64Array>())
    };
    let text = |f: fn(&GridRow) -> String| -> ArrayRef {
        Arc::new(rows.iter().map(|r| Some(f(r))).collect::<StringArray>())
    };
    let mut curves = ListBuilder::new(Float64Builder::new());
    for r in rows {
        curves.values().append_slice(&r.vgrf_101);
        curves.append(true);
    }
    let columns: Vec<ArrayRef> = COLUMNS
        .iter()
        .map(|&n| match n {
            "point" => int(|r| r.point),
            "chain" => int(|r| r.chain),
            "speed" => float(|r| r.speed),
            "step_length" => float(|r| r.step_length),
            "k" => float(|r| r.k),
            "c" => float(|r| r.c),
            "alpha" => float(|r| r.alpha),
            "status" => text(|r| r.status.to_string()),
            "iterations" => int(|r| r.iterations),
            "total_iterations" => int(|r| r.total_iterations),
            n if Summary::COLUMNS.contains(&n) => summary_column(rows, n),
            "r" => opt(|r| r.r),
            "rmse" => opt(|r| r.rmse),
            "time" => float(|r| r.time),
            "start" => text(|r| r.start.to_string()),
            "model" => text(|r| r.model.clone()),
            "vgrf_101" => Arc::new(curves.finish()) as ArrayRef,
            other => unreachable!("column {other} has no builder"),
        })
        .collect();
    Ok(RecordBatch::try_new(schema, columns)?)
}

/// Summary column `name` of `rows` (a count column as Int64, the others as Float64).
fn summary_column(rows: &[GridRow], name: &str) -> ArrayRef {
    let values = rows
        .iter()
        .map(|r| r.summary.get(name).expect("a summary column"));
    match data_type(name).0 {
        DataType::Int64 => Arc::new(Int64Array::from_iter_values(
            values.map(|v| v.as_count().expect("a count column") as i64),
        )),
        _ => Arc::new(Float64Array::from_iter_values(values.map(Value::as_f64))),
    }
}

/// Write `batches` (all of `schema`) as one Parquet file at `path`, atomically.
pub fn write(path: &Path, schema: SchemaRef, batches: &[RecordBatch]) -> anyhow::Result<()> {
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let mut w = ArrowWriter::try_new(Vec::new(), schema, Some(props))?;
    for b in batches {
        w.write(b)?;
    }
    let bytes = w.into_inner()?;
    write_atomic(path, &bytes)?;
    Ok(())
}

/// The metadata of a chain's file.
pub fn part_metadata(manifest_json: &str, chain: usize, shard: Shard) -> HashMap<String, String> {
    HashMap::from([
        (META_GRID.to_string(), manifest_json.to_string()),
        (
            META_PART.to_string(),
            serde_json::json!({"chain": chain, "shard": [shard.index, shard.count]}).to_string(),
        ),
    ])
}

/// A chain's file as read back.
pub struct PartFile {
    /// The manifest it was written under.
    pub manifest: GridManifest,
    /// Its chain.
    pub chain: usize,
    /// The shard that wrote it.
    pub shard: Shard,
    /// Its rows.
    pub batches: Vec<RecordBatch>,
}

impl PartFile {
    /// The `point` column.
    pub fn points(&self) -> Vec<usize> {
        self.column_i64("point")
            .into_iter()
            .map(|v| v as usize)
            .collect()
    }

    /// Number of rows whose status is not a success.
    pub fn failed(&self) -> usize {
        let mut n = 0;
        for b in &self.batches {
            if let Some(s) = b
                .column_by_name("status")
                .and_then(|c| c.as_any().downcast_ref::<StringArray>())
            {
                n += (0..s.len())
                    .filter(|&i| !matches!(s.value(i), "Converged" | "Acceptable"))
                    .count();
            }
        }
        n
    }

    fn column_i64(&self, name: &str) -> Vec<i64> {
        let mut v = Vec::new();
        for b in &self.batches {
            if let Some(a) = b
                .column_by_name(name)
                .and_then(|c| c.as_any().downcast_ref::<Int64Array>())
            {
                v.extend(a.values().iter().copied());
            }
        }
        v
    }
}

/// Read a chain's file (error: unreadable, or not a chain file of `adsm grid`).
pub fn read_part(path: &Path) -> anyhow::Result<PartFile> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .with_context(|| format!("{} is not a Parquet file", path.display()))?;
    let meta = builder.schema().metadata().clone();
    let manifest = meta
        .get(META_GRID)
        .and_then(|t| GridManifest::from_json(t))
        .ok_or_else(|| anyhow!("{} has no adsm grid manifest", path.display()))?;
    let part: serde_json::Value = meta
        .get(META_PART)
        .and_then(|t| serde_json::from_str(t).ok())
        .ok_or_else(|| anyhow!("{} is not a chain file of adsm grid", path.display()))?;
    let num = |v: &serde_json::Value| v.as_u64().map(|x| x as usize);
    let (Some(chain), Some(index), Some(count)) = (
        num(&part["chain"]),
        num(&part["shard"][0]),
        num(&part["shard"][1]),
    ) else {
        bail!("{}: malformed {META_PART} metadata", path.display());
    };
    let batches = builder
        .build()?
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| format!("reading {}", path.display()))?;
    Ok(PartFile {
        manifest,
        chain,
        shard: Shard { index, count },
        batches,
    })
}
