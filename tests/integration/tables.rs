//! Tidy-table writers: CSV and Parquet carry the same schema and values, writes are atomic,
//! malformed tables are rejected before any file is created.

use biodyn::table::{Column, Dict, Table, TableError, atomic_write};
use std::path::{Path, PathBuf};

/// A fresh, empty scratch folder for one test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("biodyn-tables-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// A table shaped like `kinematics`: entity columns first, NaN and empty strings included.
fn sample() -> Table {
    let mut t = Table::new("kinematics");
    t.push("subject", Column::Str(vec!["S01".into(); 5]))
        .push("trial", Column::Str(vec!["walk, fast".into(); 5]))
        .push("condition", Column::Str(vec!["".into(); 5]))
        .push("frame", Column::I64(vec![0, 1, -2, i64::MAX, i64::MIN]))
        .push("time_s", Column::F64(vec![0.0, 0.01, 0.02, 0.03, 0.04]))
        .push(
            "joint",
            Column::Str(vec![
                "hip_r".into(),
                "knee \"r\"".into(),
                "Gelenk_ü".into(),
                "".into(),
                "a\nb".into(),
            ]),
        )
        .push(
            "q",
            Column::F64(vec![0.1, f64::NAN, -0.0, 1e-300, -123456.789]),
        )
        .push(
            "euler_deg",
            Column::F64(vec![f64::NAN, f64::NAN, 90.0, std::f64::consts::PI, 5e300]),
        );
    t
}

/// Equal names, column kinds and values; NaN equals NaN, -0.0 differs from 0.0.
fn assert_same(a: &Table, b: &Table) {
    assert_eq!(a.names, b.names, "column names");
    assert_eq!(a.columns.len(), b.columns.len());
    for ((name, x), y) in a.names.iter().zip(&a.columns).zip(&b.columns) {
        match (x, y) {
            (Column::F64(x), Column::F64(y)) => {
                assert_eq!(x.len(), y.len(), "column {name}");
                for (r, (u, v)) in x.iter().zip(y).enumerate() {
                    assert!(
                        u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()),
                        "column {name} row {r}: {u} vs {v}"
                    );
                }
            }
            (Column::I64(x), Column::I64(y)) => assert_eq!(x, y, "column {name}"),
            (Column::Str(_) | Column::Dict(_), Column::Str(_) | Column::Dict(_)) => {
                assert_eq!(x.texts(), y.texts(), "column {name}")
            }
            _ => panic!("column {name}: kinds differ: {x:?} vs {y:?}"),
        }
    }
}

/// Parse a CSV written by `write_csv`, typing columns like `like` (empty F64 field = NaN).
fn read_csv_like(path: &Path, like: &Table) -> Table {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(header, like.names, "CSV header");
    let mut cols: Vec<Column> = like
        .columns
        .iter()
        .map(|c| match c {
            Column::F64(_) => Column::F64(vec![]),
            Column::I64(_) => Column::I64(vec![]),
            Column::Str(_) | Column::Dict(_) => Column::Str(vec![]),
        })
        .collect();
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(rec.len(), cols.len());
        for (c, field) in cols.iter_mut().zip(rec.iter()) {
            match c {
                Column::F64(v) if field.is_empty() => v.push(f64::NAN),
                Column::F64(v) => v.push(field.parse().unwrap()),
                Column::I64(v) => v.push(field.parse().unwrap()),
                Column::Str(v) => v.push(field.to_string()),
                Column::Dict(_) => unreachable!("read back as Str"),
            }
        }
    }
    Table {
        name: like.name.clone(),
        names: like.names.clone(),
        columns: cols,
    }
}

#[test]
fn csv_and_parquet_round_trip_with_the_same_schema_and_values() {
    let dir = scratch("roundtrip");
    let t = sample();
    t.write_csv(&dir.join("kinematics.csv")).unwrap();
    t.write_parquet(&dir.join("kinematics.parquet")).unwrap();
    assert_eq!(listing(&dir), ["kinematics.csv", "kinematics.parquet"]);

    let pq = Table::read_parquet(&dir.join("kinematics.parquet")).unwrap();
    assert_eq!(pq.name, "kinematics");
    assert_same(&t, &pq);
    let csv = read_csv_like(&dir.join("kinematics.csv"), &t);
    assert_same(&csv, &pq);

    // The Parquet schema itself: Float64 / Int64 / String, NaN stored as NaN, no nulls.
    use polars::prelude::{DataType, ParquetReader, SerReader};
    let df = ParquetReader::new(std::fs::File::open(dir.join("kinematics.parquet")).unwrap())
        .finish()
        .unwrap();
    assert_eq!(df.height(), 5);
    let dtypes: Vec<(String, DataType)> = df
        .columns()
        .iter()
        .map(|c| (c.name().to_string(), c.dtype().clone()))
        .collect();
    let expected = [
        ("subject", DataType::String),
        ("trial", DataType::String),
        ("condition", DataType::String),
        ("frame", DataType::Int64),
        ("time_s", DataType::Float64),
        ("joint", DataType::String),
        ("q", DataType::Float64),
        ("euler_deg", DataType::Float64),
    ];
    assert_eq!(
        dtypes,
        expected.map(|(n, d)| (n.to_string(), d)).to_vec(),
        "Parquet schema"
    );
    for c in df.columns() {
        assert_eq!(c.null_count(), 0, "column {} has nulls", c.name());
    }
    let q: Vec<f64> = df
        .column("q")
        .unwrap()
        .f64()
        .unwrap()
        .no_null_iter()
        .collect();
    assert!(q[1].is_nan());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn empty_table_round_trips() {
    let dir = scratch("empty");
    let mut t = Table::new("marker_fit");
    t.push("marker", Column::Str(vec![]))
        .push("frame", Column::I64(vec![]))
        .push("error", Column::F64(vec![]));
    t.write_csv(&dir.join("marker_fit.csv")).unwrap();
    t.write_parquet(&dir.join("marker_fit.parquet")).unwrap();
    let pq = Table::read_parquet(&dir.join("marker_fit.parquet")).unwrap();
    assert_same(&t, &pq);
    assert_same(&read_csv_like(&dir.join("marker_fit.csv"), &t), &pq);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn overwriting_replaces_the_whole_file() {
    let dir = scratch("overwrite");
    let p = dir.join("t.parquet");
    sample().write_parquet(&p).unwrap();
    let mut small = Table::new("t");
    small.push("x", Column::F64(vec![1.0]));
    small.write_parquet(&p).unwrap();
    assert_same(&small, &Table::read_parquet(&p).unwrap());
    assert_eq!(listing(&dir), ["t.parquet"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_write_leaves_no_file_and_keeps_the_old_one() {
    let dir = scratch("atomic");
    // Body fails half-way: neither the target nor the .partial remains.
    let p = dir.join("half.csv");
    let r = atomic_write(&p, |f| {
        use std::io::Write;
        f.write_all(b"subject,trial\nS01,").unwrap();
        Err(TableError::Io {
            path: p.display().to_string(),
            source: std::io::Error::other("disk full"),
        })
    });
    assert!(r.is_err());
    assert_eq!(listing(&dir), Vec::<String>::new());

    // An existing file is left untouched by a failing write.
    std::fs::write(&p, b"old").unwrap();
    let r = atomic_write(&p, |_| {
        Err(TableError::Io {
            path: p.display().to_string(),
            source: std::io::Error::other("boom"),
        })
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&p).unwrap(), b"old");
    assert_eq!(listing(&dir), ["half.csv"]);

    // Unwritable location: the error names the file; nothing is created.
    let missing = dir.join("no/such/dir/kinematics.parquet");
    let e = sample().write_parquet(&missing).unwrap_err();
    assert!(
        e.to_string().contains("kinematics.parquet"),
        "error names the file: {e}"
    );
    let e = sample()
        .write_csv(&dir.join("no/such/dir/kinematics.csv"))
        .unwrap_err();
    assert!(e.to_string().contains("kinematics.csv"), "{e}");
    assert_eq!(listing(&dir), ["half.csv"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_tables_are_rejected_before_any_file_is_written() {
    let dir = scratch("ragged");
    let mut ragged = Table::new("kinematics");
    ragged
        .push("frame", Column::I64(vec![0, 1, 2]))
        .push("q", Column::F64(vec![0.0, 1.0]));
    for e in [
        ragged.write_csv(&dir.join("r.csv")).unwrap_err(),
        ragged.write_parquet(&dir.join("r.parquet")).unwrap_err(),
    ] {
        match &e {
            TableError::Ragged {
                table,
                column,
                len,
                expected,
            } => {
                assert_eq!((table.as_str(), column.as_str()), ("kinematics", "q"));
                assert_eq!((*len, *expected), (2, 3));
            }
            other => panic!("expected Ragged, got {other}"),
        }
    }

    let mut dup = Table::new("dup");
    dup.push("q", Column::F64(vec![0.0]))
        .push("q", Column::F64(vec![1.0]));
    assert!(matches!(
        dup.write_parquet(&dir.join("d.parquet")),
        Err(TableError::Schema { .. })
    ));
    assert!(matches!(
        dup.write_csv(&dir.join("d.csv")),
        Err(TableError::Schema { .. })
    ));

    let mismatched = Table {
        name: "m".into(),
        names: vec!["a".into(), "b".into()],
        columns: vec![Column::F64(vec![0.0])],
    };
    assert!(matches!(
        mismatched.write_parquet(&dir.join("m.parquet")),
        Err(TableError::Schema { .. })
    ));
    assert_eq!(listing(&dir), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reading_a_bad_parquet_file_names_it() {
    let dir = scratch("badread");
    let e = Table::read_parquet(&dir.join("absent.parquet")).unwrap_err();
    assert!(e.to_string().contains("absent.parquet"), "{e}");
    let junk = dir.join("junk.parquet");
    std::fs::write(&junk, b"subject,trial\nS01,walk\n").unwrap();
    let e = Table::read_parquet(&junk).unwrap_err();
    assert!(e.to_string().contains("junk.parquet"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dictionary_text_columns_write_the_same_files_as_plain_text() {
    // `Column::Dict` is an in-memory encoding only: the same values as `Column::Str`
    // give byte-identical CSV and the same Parquet contents (read back as Str).
    let dir = scratch("dict");
    let plain = sample();
    let mut dict = sample();
    for c in dict.columns.iter_mut() {
        if let Column::Str(v) = c {
            let mut d = Dict::default();
            for s in v.iter() {
                d.push(s);
            }
            *c = Column::Dict(d);
        }
    }
    // Runs and repeats: one level per distinct value.
    let subject = &dict.columns[0];
    assert!(matches!(subject, Column::Dict(d) if d.levels.len() == 1 && d.len() == 5));
    for (t, tag) in [(&plain, "plain"), (&dict, "dict")] {
        t.write_csv(&dir.join(format!("{tag}.csv"))).unwrap();
        t.write_parquet(&dir.join(format!("{tag}.parquet")))
            .unwrap();
    }
    assert_eq!(
        std::fs::read(dir.join("plain.csv")).unwrap(),
        std::fs::read(dir.join("dict.csv")).unwrap()
    );
    let back = Table::read_parquet(&dir.join("dict.parquet")).unwrap();
    assert_same(&plain, &back);
    assert_same(&dict, &back);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dictionary_columns_with_many_levels_empty_tables_and_bad_codes() {
    let dir = scratch("dict-edge");
    // 300 distinct values, repeated out of order: round trip through CSV and Parquet.
    let mut d = Dict::default();
    let values: Vec<String> = (0..900).map(|i| format!("m{}", (i * 7) % 300)).collect();
    for v in &values {
        d.push(v);
    }
    assert_eq!(d.levels.len(), 300);
    let mut t = Table::new("many");
    t.push("marker", Column::Dict(d))
        .push("x", Column::F64((0..900).map(|i| i as f64).collect()));
    t.write_parquet(&dir.join("many.parquet")).unwrap();
    t.write_csv(&dir.join("many.csv")).unwrap();
    let back = Table::read_parquet(&dir.join("many.parquet")).unwrap();
    assert_eq!(
        back.columns[0].texts().unwrap(),
        values.iter().map(String::as_str).collect::<Vec<_>>()
    );
    assert_same(&read_csv_like(&dir.join("many.csv"), &back), &back);
    // An empty table with a dictionary column.
    let mut e = Table::new("empty");
    e.push("marker", Column::Dict(Dict::default()))
        .push("x", Column::F64(vec![]));
    e.write_parquet(&dir.join("empty.parquet")).unwrap();
    assert_eq!(
        Table::read_parquet(&dir.join("empty.parquet"))
            .unwrap()
            .n_rows(),
        0
    );
    // A code outside the levels is a schema error, not a panic or a silent null.
    let mut bad = Table::new("bad");
    bad.push(
        "marker",
        Column::Dict(Dict {
            levels: vec!["a".into()],
            codes: vec![0, 1],
        }),
    );
    let err = bad.write_csv(&dir.join("bad.csv")).unwrap_err().to_string();
    assert!(err.contains("code 1") && err.contains("1 levels"), "{err}");
    assert!(bad.write_parquet(&dir.join("bad.parquet")).is_err());
    assert!(!dir.join("bad.csv").exists() && !dir.join("bad.parquet").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dictionary_push_finds_runs_cycles_and_new_values() {
    let mut d = Dict::default();
    for v in ["a", "a", "b", "c", "a", "b", "c", "d", "a", "c", "c", "b"] {
        d.push(v);
    }
    assert_eq!(d.levels, ["a", "b", "c", "d"]);
    assert_eq!(d.codes, [0, 0, 1, 2, 0, 1, 2, 3, 0, 2, 2, 1]);
}

/// The Parquet files of two trials whose text columns have different levels read back in
/// Polars as the same global `Categorical` (not per-file `Enum`s), so they stack into one
/// frame with the right values — what `pl.concat` / `scan_parquet("*/kinematics.parquet")`
/// over a session needs. Repeated floats are written as the same text as single ones.
#[test]
fn parquet_files_of_different_trials_concatenate() {
    use polars::prelude::{DataType, ParquetReader, SerReader};
    let dir = scratch("concat");
    let table = |trial: &str, joints: &[&str], t0: f64| {
        let mut d = Dict::default();
        let mut time = Vec::new();
        for k in 0..3 {
            for j in joints {
                d.push(j);
                time.push(t0 + 0.01 * k as f64);
            }
        }
        let n = time.len();
        let mut t = Table::new("kinematics");
        t.push("trial", Column::Dict(Dict::repeat(trial, n)))
            .push("time_s", Column::F64(time))
            .push("joint", Column::Dict(d))
            .push(
                "q",
                Column::F64((0..n).map(|i| -0.5 + i as f64 / 7.0).collect()),
            );
        t
    };
    let a = table("t1", &["hip", "knee"], 0.0);
    let mut b = table("t2", &["knee", "ankle", "hip"], 2.5);
    // -0.0 next to 0.0: equal as numbers, different as text.
    if let Column::F64(q) = &mut b.columns[3] {
        q[0] = -0.0;
        q[1] = 0.0;
    }
    a.write_parquet(&dir.join("a.parquet")).unwrap();
    b.write_parquet(&dir.join("b.parquet")).unwrap();
    b.write_csv(&dir.join("b.csv")).unwrap();
    let read = |f: &str| {
        ParquetReader::new(std::fs::File::open(dir.join(f)).unwrap())
            .finish()
            .unwrap()
    };
    let (mut da, db) = (read("a.parquet"), read("b.parquet"));
    for c in ["trial", "joint"] {
        let dt = da.column(c).unwrap().dtype().clone();
        assert!(matches!(dt, DataType::Categorical(..)), "{c}: {dt:?}");
    }
    da.vstack_mut(&db).unwrap();
    let joints: Vec<String> = da
        .column("joint")
        .unwrap()
        .cast(&DataType::String)
        .unwrap()
        .str()
        .unwrap()
        .no_null_iter()
        .map(str::to_string)
        .collect();
    let expected: Vec<&str> =
        [a.columns[2].texts().unwrap(), b.columns[2].texts().unwrap()].concat();
    assert_eq!(joints, expected);
    // The CSV repeats each frame's time once per joint, as the same text; -0.0 stays -0.0.
    let csv = std::fs::read_to_string(dir.join("b.csv")).unwrap();
    let field = |i: usize| -> Vec<&str> {
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(i).unwrap())
            .collect()
    };
    assert_eq!(&field(1)[..4], ["2.5", "2.5", "2.5", "2.51"]);
    assert_eq!(&field(3)[..2], ["-0.0", "0.0"]);
    assert_same(&read_csv_like(&dir.join("b.csv"), &b), &b);
    let _ = std::fs::remove_dir_all(&dir);
}
