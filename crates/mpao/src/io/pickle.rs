//! NumPy `.npy` files that hold one pickled Python object (`np.save(f, obj, allow_pickle=True)`
//! of a dict, as the MPAO release's `scenes_dict.npy` and `train_val_test_split.npy`), read
//! without Python: the `.npy` header names an object array (`'descr': '|O'`), the rest is a
//! pickle stream, unpickled by serde-pickle into `Py` values.
//!
//! NumPy arrays and scalars inside are pickled as calls to NumPy functions, which serde-pickle
//! cannot run; with its "keep restore state" option they come out as the state tuples those
//! calls get, `(1, shape, dtype, fortran, data)` for an array and `(dtype, data)` for a scalar,
//! and they are decoded here. A dtype is either its constructor arguments (`('f8', False,
//! True)`, when the stream refers back to a dtype met before) or its own state tuple (`(3, '<',
//! None, None, None, elsize, alignment, flags)`, at its first appearance), which names the byte
//! order but not the kind: such numbers are kept as raw bytes (`Num::Raw`) and read as floats or
//! integers by the accessor the caller picks (`Py::floats`, `Py::int`).

use crate::error::{Error, Result};
use serde_pickle::{HashableValue as H, Value as V};
use std::path::Path;

/// A Python value as far as mpao needs one.
#[derive(Debug, Clone, PartialEq)]
pub enum Py {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Bytes(Vec<u8>),
    /// A list, tuple or set.
    List(Vec<Py>),
    /// Keys and values in the stream's order.
    Dict(Vec<(Py, Py)>),
    /// A NumPy array: its shape and elements in C order.
    Array {
        shape: Vec<usize>,
        items: Vec<Py>,
    },
    /// A NumPy number whose dtype the stream does not name (see the module's notes).
    Raw(Num),
}

/// The bytes of one NumPy number of unnamed kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Num {
    pub bytes: Vec<u8>,
    pub little: bool,
}

impl Num {
    fn f64(&self) -> Option<f64> {
        let b = &self.bytes;
        let v = match b.len() {
            8 => {
                let a: [u8; 8] = b[..].try_into().ok()?;
                if self.little { f64::from_le_bytes(a) } else { f64::from_be_bytes(a) }
            }
            4 => {
                let a: [u8; 4] = b[..].try_into().ok()?;
                (if self.little { f32::from_le_bytes(a) } else { f32::from_be_bytes(a) }) as f64
            }
            _ => return None,
        };
        // An integer's bytes read as a float are a tiny subnormal (or 0): refuse those.
        (v.is_finite() && (v == 0.0 || v.abs() >= f64::MIN_POSITIVE)).then_some(v)
    }

    fn i64(&self) -> Option<i64> {
        let b = &self.bytes;
        match b.len() {
            8 => {
                let a: [u8; 8] = b[..].try_into().ok()?;
                Some(if self.little { i64::from_le_bytes(a) } else { i64::from_be_bytes(a) })
            }
            4 => {
                let a: [u8; 4] = b[..].try_into().ok()?;
                Some((if self.little { i32::from_le_bytes(a) } else { i32::from_be_bytes(a) }) as i64)
            }
            _ => None,
        }
    }
}

impl Py {
    /// The value of `key` in a dict with string keys.
    pub fn get(&self, key: &str) -> Option<&Py> {
        match self {
            Py::Dict(kv) => kv.iter().find(|(k, _)| matches!(k, Py::Str(s) if s == key)).map(|(_, v)| v),
            _ => None,
        }
    }

    /// A sequence of numbers (list, tuple, array of any shape, flattened) as floats.
    pub fn floats(&self) -> Option<Vec<f64>> {
        match self {
            Py::List(v) | Py::Array { items: v, .. } => v.iter().map(Py::float).collect(),
            _ => None,
        }
    }

    /// A number as a float (bools are not numbers here).
    pub fn float(&self) -> Option<f64> {
        match self {
            Py::Int(i) => Some(*i as f64),
            Py::Float(f) => Some(*f),
            Py::Raw(n) => n.f64(),
            Py::Array { items, .. } if items.len() == 1 => items[0].float(),
            _ => None,
        }
    }

    /// A whole number (an integral float counts; a raw number is read as an integer when its
    /// bytes make a plausible one, else as a float).
    pub fn int(&self) -> Option<i64> {
        let whole = |f: f64| (f.fract() == 0.0 && f.abs() < 2f64.powi(53)).then_some(f as i64);
        match self {
            Py::Int(i) => Some(*i),
            Py::Float(f) => whole(*f),
            Py::Raw(n) => n.i64().filter(|i| i.unsigned_abs() < 1 << 31).or_else(|| n.f64().and_then(whole)),
            Py::Array { items, .. } if items.len() == 1 => items[0].int(),
            _ => None,
        }
    }

    /// A string (a NumPy string scalar too).
    pub fn str(&self) -> Option<&str> {
        match self {
            Py::Str(s) => Some(s),
            Py::Array { items, .. } if items.len() == 1 => items[0].str(),
            _ => None,
        }
    }

    /// A sequence of strings (list, tuple or string array).
    pub fn strs(&self) -> Option<Vec<String>> {
        match self {
            Py::List(v) | Py::Array { items: v, .. } => v.iter().map(|x| x.str().map(str::to_string)).collect(),
            _ => None,
        }
    }

    /// Short name of the value's kind, for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Py::None => "None",
            Py::Bool(_) => "a bool",
            Py::Int(_) => "an int",
            Py::Float(_) => "a float",
            Py::Str(_) => "a string",
            Py::Bytes(_) => "bytes",
            Py::List(_) => "a list",
            Py::Dict(_) => "a dict",
            Py::Array { .. } => "an array",
            Py::Raw(_) => "a number",
        }
    }
}

/// Reads a `.npy` file holding one pickled object (a 0-d object array) and unpickles it.
pub fn read_npy_object(path: &Path) -> Result<Py> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |msg: String| Error::invalid(path, "npy", msg);
    let (header, data) = crate::io::npy::split_header(&bytes).map_err(bad)?;
    let header = String::from_utf8_lossy(header);
    if !header.replace(' ', "").contains("'descr':'|O'") {
        return Err(bad(format!(
            "not a pickled object array (header {}); save it with np.save(f, obj, allow_pickle=True)",
            header.trim()
        )));
    }
    let stream = &bytes[data..];
    check_pickle(stream).map_err(|m| bad(format!("refused pickle: {m}")))?;
    let opts = serde_pickle::DeOptions::new().keep_restore_state().replace_unresolved_globals();
    let v = crate::guard::guarded(path, "npy", || {
        serde_pickle::value_from_slice(stream, opts).map_err(|e| bad(format!("malformed pickle: {e}")))
    })?;
    let py = convert(v).map_err(bad)?;
    // np.save wraps the object in a 0-d array.
    Ok(match py {
        Py::Array { shape, mut items } if shape.is_empty() && items.len() == 1 => items.remove(0),
        other => other,
    })
}

/// A dtype: `Some(kind string)` from constructor arguments ('f8', '<U12', 'O8', …), or the
/// byte order and element size from a state tuple (kind unnamed; elsize −1 for fixed sizes).
enum Dtype {
    Named(String),
    State { little: bool, elsize: i64 },
}

fn dtype(v: &V) -> Option<Dtype> {
    match v {
        V::Tuple(t) if t.len() == 3 => match &t[0] {
            V::String(s) => Some(Dtype::Named(s.clone())),
            _ => None,
        },
        V::Tuple(t) if t.len() >= 8 && matches!(t[0], V::I64(_)) => {
            let order = match &t[1] {
                V::String(s) => s.as_str(),
                _ => return None,
            };
            let elsize = match t[5] {
                V::I64(e) => e,
                _ => return None,
            };
            Some(Dtype::State { little: order != ">", elsize })
        }
        _ => None,
    }
}

/// One element of `size` bytes of dtype `d`.
fn element(d: &Dtype, b: &[u8]) -> std::result::Result<Py, String> {
    let num = |little| Py::Raw(Num { bytes: b.to_vec(), little });
    Ok(match d {
        Dtype::State { little, elsize } if *elsize > 0 && *elsize % 4 == 0 && b.len() == *elsize as usize => {
            // A flexible type of named size: UCS-4 text (NumPy's 'U'); its own zero padding cut.
            let chars: Option<String> = b
                .chunks_exact(4)
                .map(|c| {
                    let u = if *little {
                        u32::from_le_bytes([c[0], c[1], c[2], c[3]])
                    } else {
                        u32::from_be_bytes([c[0], c[1], c[2], c[3]])
                    };
                    char::from_u32(u)
                })
                .collect();
            Py::Str(chars.ok_or("a string array with invalid characters")?.trim_end_matches('\0').to_string())
        }
        Dtype::State { little, .. } => num(*little),
        Dtype::Named(s) => {
            let little = !s.starts_with('>');
            let t = s.trim_start_matches(['<', '>', '|', '=']);
            let le8 = |b: &[u8]| {
                b.try_into().ok().map(|a: [u8; 8]| {
                    if little {
                        a
                    } else {
                        let mut r = a;
                        r.reverse();
                        r
                    }
                })
            };
            let le4 = |b: &[u8]| {
                b.try_into().ok().map(|a: [u8; 4]| {
                    if little {
                        a
                    } else {
                        let mut r = a;
                        r.reverse();
                        r
                    }
                })
            };
            match t {
                "f8" => Py::Float(f64::from_le_bytes(le8(b).ok_or("f8 element of the wrong size")?)),
                "f4" => Py::Float(f32::from_le_bytes(le4(b).ok_or("f4 element of the wrong size")?) as f64),
                "i8" => Py::Int(i64::from_le_bytes(le8(b).ok_or("i8 element of the wrong size")?)),
                "i4" => Py::Int(i32::from_le_bytes(le4(b).ok_or("i4 element of the wrong size")?) as i64),
                "b1" | "?" => Py::Bool(b.first().is_some_and(|x| *x != 0)),
                u if u.starts_with('U') => element(&Dtype::State { little, elsize: b.len() as i64 }, b)?,
                other => return Err(format!("NumPy dtype '{other}' is not supported (floats, ints, bools, strings)")),
            }
        }
    })
}

fn convert(v: V) -> std::result::Result<Py, String> {
    Ok(match v {
        V::None => Py::None,
        V::Bool(b) => Py::Bool(b),
        V::I64(i) => Py::Int(i),
        V::Int(i) => Py::Int(i64::try_from(i).map_err(|_| "an integer beyond 64 bits")?),
        V::F64(f) => Py::Float(f),
        V::String(s) => Py::Str(s),
        V::Bytes(b) => Py::Bytes(b),
        V::List(v) => Py::List(v.into_iter().map(convert).collect::<std::result::Result<_, _>>()?),
        V::Set(v) | V::FrozenSet(v) => Py::List(v.into_iter().map(hashable).collect::<std::result::Result<_, _>>()?),
        V::Tuple(t) => tuple(t)?,
        V::Dict(m) => Py::Dict(
            m.into_iter().map(|(k, v)| Ok((hashable(k)?, convert(v)?))).collect::<std::result::Result<_, String>>()?,
        ),
    })
}

/// A tuple, or the NumPy array or scalar it is the state of.
fn tuple(t: Vec<V>) -> std::result::Result<Py, String> {
    // An array: (1, shape, dtype, fortran, data).
    if let [V::I64(1), V::Tuple(shape), d, V::Bool(fortran), data] = &t[..]
        && let Some(d) = dtype(d)
    {
        let shape: Vec<usize> = shape
            .iter()
            .map(|s| match s {
                V::I64(n) if *n >= 0 => Ok(*n as usize),
                _ => Err("an array shape that is not a tuple of sizes".to_string()),
            })
            .collect::<std::result::Result<_, _>>()?;
        if *fortran && shape.len() > 1 {
            return Err("a Fortran-ordered array (save it C-ordered)".into());
        }
        let count: usize = shape.iter().product();
        let items = match data {
            // Object arrays carry their items as a list.
            V::List(v) => v.iter().cloned().map(convert).collect::<std::result::Result<Vec<_>, _>>()?,
            V::Bytes(b) => {
                if count == 0 {
                    Vec::new()
                } else if b.len() < count || !b.len().is_multiple_of(count) {
                    return Err(format!("an array of {count} items with {} bytes of data", b.len()));
                } else {
                    b.chunks_exact(b.len() / count).map(|c| element(&d, c)).collect::<std::result::Result<_, _>>()?
                }
            }
            _ => return Err("an array whose data is neither bytes nor a list".into()),
        };
        if items.len() != count {
            return Err(format!("an array of shape {shape:?} with {} items", items.len()));
        }
        return Ok(Py::Array { shape, items });
    }
    // A scalar: (dtype, data).
    if let [d, V::Bytes(b)] = &t[..]
        && let Some(d) = dtype(d)
    {
        return element(&d, b);
    }
    Ok(Py::List(t.into_iter().map(convert).collect::<std::result::Result<_, _>>()?))
}

/// A dict key or set member: the same as a value.
fn hashable(k: H) -> std::result::Result<Py, String> {
    convert(k.into_value())
}

/// The MPAO release's `scenes_dict.npy`: per scene its `base_position` (3 numbers),
/// `num_rotations` (a positive whole number) and `vertical_angles` (numbers; may be absent).
pub fn read_scenes_dict(path: &Path) -> Result<std::collections::BTreeMap<String, crate::release::ScenePose>> {
    let v = read_npy_object(path)?;
    let Py::Dict(entries) = &v else {
        return Err(Error::invalid(path, "scenes", format!("expected a dict of scenes, got {}", v.kind())));
    };
    let mut out = std::collections::BTreeMap::new();
    for (k, s) in entries {
        let name =
            k.str().ok_or_else(|| Error::invalid(path, "scenes", format!("a scene key that is {}", k.kind())))?;
        let field = |f: &str| Error::invalid(path, format!("{name}.{f}"), "missing or not as expected");
        let base = s.get("base_position").and_then(Py::floats).ok_or_else(|| field("base_position"))?;
        let base: [f64; 3] = base.try_into().map_err(|b: Vec<f64>| {
            Error::invalid(path, format!("{name}.base_position"), format!("{} numbers, expected 3", b.len()))
        })?;
        if base.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(path, format!("{name}.base_position"), format!("{base:?} is not finite")));
        }
        let n = s.get("num_rotations").and_then(Py::int).ok_or_else(|| field("num_rotations"))?;
        if !(1..=360).contains(&n) {
            return Err(Error::invalid(path, format!("{name}.num_rotations"), format!("{n} (expected 1 to 360)")));
        }
        let vertical_angles = match s.get("vertical_angles") {
            None => Vec::new(),
            Some(a) => a.floats().or_else(|| a.float().map(|x| vec![x])).ok_or_else(|| field("vertical_angles"))?,
        };
        out.insert(
            name.to_string(),
            crate::release::ScenePose { base_position: base, num_rotations: n as u32, vertical_angles },
        );
    }
    Ok(out)
}

/// The release's `train_val_test_split.npy`: a dict of split name (train, val or validation,
/// test) → scene names; scene → split.
pub fn read_split(path: &Path) -> Result<std::collections::BTreeMap<String, crate::split::Split>> {
    use crate::split::Split;
    let v = read_npy_object(path)?;
    let Py::Dict(entries) = &v else {
        return Err(Error::invalid(path, "splits", format!("expected a dict of split → scenes, got {}", v.kind())));
    };
    let mut out = std::collections::BTreeMap::new();
    for (k, names) in entries {
        let key = k.str().unwrap_or("").to_ascii_lowercase();
        let split = match key.as_str() {
            "train" => Split::Train,
            "val" | "valid" | "validation" => Split::Val,
            "test" => Split::Test,
            other => return Err(Error::invalid(path, "splits", format!("unknown split '{other}' (train, val, test)"))),
        };
        let names = names
            .strs()
            .ok_or_else(|| Error::invalid(path, key.clone(), format!("expected scene names, got {}", names.kind())))?;
        for n in names {
            if let Some(prev) = out.insert(n.clone(), split)
                && prev != split
            {
                return Err(Error::invalid(path, "splits", format!("scene {n} is in both {prev} and {split}")));
            }
        }
    }
    Ok(out)
}

/// Measures what a pickle stream would unpickle to, without unpickling it: the nesting depth
/// and the number of values of its result, counting each value reached through the memo as
/// often as it is reached (serde-pickle copies them). serde-pickle converts values recursively
/// and copies memo references, so a deep or self-multiplying stream would overflow the stack or
/// exhaust memory there; this refuses them first (`limits::MAX_PICKLE_DEPTH`,
/// `MAX_PICKLE_VALUES`). A stream this scan does not understand is left to serde-pickle, whose
/// error then names the problem.
pub fn check_pickle(stream: &[u8]) -> std::result::Result<(), String> {
    use crate::io::limits::{MAX_PICKLE_DEPTH, MAX_PICKLE_VALUES};
    let Some(top) = PickleGraph::scan(stream) else { return Ok(()) };
    let (depth, values) = top.measure();
    if depth > MAX_PICKLE_DEPTH {
        return Err(format!("values nested more than {MAX_PICKLE_DEPTH} levels deep"));
    }
    if values > MAX_PICKLE_VALUES {
        return Err(format!("shared references make it expand to more than {MAX_PICKLE_VALUES} values (the limit)"));
    }
    Ok(())
}

/// The values above the last mark, taken off the stack (None without a mark, or when values
/// under it were popped since: serde-pickle refuses such a stream).
fn above_mark(stack: &mut Vec<u32>, marks: &mut Vec<usize>) -> Option<Vec<u32>> {
    let m = marks.pop()?;
    (m <= stack.len()).then(|| stack.split_off(m))
}

/// The items of the container on top of the stack (None for a scalar: not a container).
fn container<'a>(children: &'a mut [Vec<u32>], stack: &[u32]) -> Option<&'a mut Vec<u32>> {
    match *stack.last()? {
        0 => None,
        c => children.get_mut(c as usize),
    }
}

/// The pickle machine run on shapes only: every value is a node (0: any scalar), a container
/// node lists the nodes put into it.
struct PickleGraph {
    children: Vec<Vec<u32>>,
    top: u32,
}

impl PickleGraph {
    /// None when the stream ends early or uses an opcode or stack shape this scan does not
    /// follow (serde-pickle reports those).
    fn scan(b: &[u8]) -> Option<PickleGraph> {
        let mut children: Vec<Vec<u32>> = vec![Vec::new()];
        let mut stack: Vec<u32> = Vec::new();
        let mut marks: Vec<usize> = Vec::new();
        let mut memo: std::collections::HashMap<u64, u32> = std::collections::HashMap::new();
        let mut at = 0usize;
        let take = |at: &mut usize, n: usize| -> Option<&[u8]> {
            let s = b.get(*at..at.checked_add(n)?)?;
            *at += n;
            Some(s)
        };
        let le = |s: &[u8]| s.iter().rev().fold(0u64, |a, &x| (a << 8) | x as u64);
        let line = |at: &mut usize| -> Option<&[u8]> {
            let n = b.get(*at..)?.iter().position(|&c| c == b'\n')?;
            let s = &b[*at..*at + n];
            *at += n + 1;
            Some(s)
        };
        let new_node = |children: &mut Vec<Vec<u32>>, items: Vec<u32>| -> u32 {
            children.push(items);
            (children.len() - 1) as u32
        };
        loop {
            let op = *take(&mut at, 1)?.first()?;
            match op {
                b'.' => return Some(PickleGraph { top: stack.pop()?, children }),
                // Scalars with their arguments.
                b'N' | 0x88 | 0x89 => stack.push(0),
                b'K' => stack.push(take(&mut at, 1).map(|_| 0)?),
                b'M' => stack.push(take(&mut at, 2).map(|_| 0)?),
                b'J' => stack.push(take(&mut at, 4).map(|_| 0)?),
                b'G' => stack.push(take(&mut at, 8).map(|_| 0)?),
                b'F' | b'I' | b'L' | b'S' | b'V' => stack.push(line(&mut at).map(|_| 0)?),
                0x8a | b'U' | b'C' | 0x8c => {
                    let n = le(take(&mut at, 1)?) as usize;
                    stack.push(take(&mut at, n).map(|_| 0)?)
                }
                0x8b | b'T' | b'X' | b'B' => {
                    let n = le(take(&mut at, 4)?) as usize;
                    stack.push(take(&mut at, n).map(|_| 0)?)
                }
                0x8d | 0x8e | 0x96 => {
                    let n = usize::try_from(le(take(&mut at, 8)?)).ok()?;
                    stack.push(take(&mut at, n).map(|_| 0)?)
                }
                b'c' => {
                    line(&mut at)?;
                    line(&mut at)?;
                    stack.push(0)
                }
                0x93 => {
                    stack.pop()?;
                    stack.pop()?;
                    stack.push(0)
                }
                b'P' => stack.push(line(&mut at).map(|_| 0)?),
                b'Q' => {
                    stack.pop()?;
                    stack.push(0)
                }
                0x82 => stack.push(take(&mut at, 1).map(|_| 0)?),
                0x83 => stack.push(take(&mut at, 2).map(|_| 0)?),
                0x84 => stack.push(take(&mut at, 4).map(|_| 0)?),
                0x97 => stack.push(0),
                0x98 => {}
                // Framing and protocol.
                0x80 => drop(take(&mut at, 1)?),
                0x95 => drop(take(&mut at, 8)?),
                // Stack and memo.
                b'(' => marks.push(stack.len()),
                b'0' => drop(stack.pop()?),
                b'1' => stack.truncate(marks.pop()?),
                b'2' => stack.push(*stack.last()?),
                b'p' => {
                    let k = std::str::from_utf8(line(&mut at)?).ok()?.trim().parse().ok()?;
                    memo.insert(k, *stack.last()?);
                }
                b'q' => drop(memo.insert(le(take(&mut at, 1)?), *stack.last()?)),
                b'r' => drop(memo.insert(le(take(&mut at, 4)?), *stack.last()?)),
                0x94 => drop(memo.insert(memo.len() as u64, *stack.last()?)),
                b'g' => {
                    let k: u64 = std::str::from_utf8(line(&mut at)?).ok()?.trim().parse().ok()?;
                    stack.push(*memo.get(&k)?)
                }
                b'h' => stack.push(*memo.get(&le(take(&mut at, 1)?))?),
                b'j' => stack.push(*memo.get(&le(take(&mut at, 4)?))?),
                // Containers.
                b']' | b'}' | b')' | 0x8f => {
                    let n = new_node(&mut children, Vec::new());
                    stack.push(n)
                }
                b'l' | b't' | b'd' | 0x91 | b'o' => {
                    let items = above_mark(&mut stack, &mut marks)?;
                    let n = new_node(&mut children, items);
                    stack.push(n)
                }
                b'i' => {
                    line(&mut at)?;
                    line(&mut at)?;
                    let items = above_mark(&mut stack, &mut marks)?;
                    let n = new_node(&mut children, items);
                    stack.push(n)
                }
                0x85..=0x87 => {
                    let k = (op - 0x84) as usize;
                    let items = stack.split_off(stack.len().checked_sub(k)?);
                    let n = new_node(&mut children, items);
                    stack.push(n)
                }
                b'R' | 0x81 | 0x92 => {
                    let k = if op == 0x92 { 3 } else { 2 };
                    let items = stack.split_off(stack.len().checked_sub(k)?);
                    let n = new_node(&mut children, items);
                    stack.push(n)
                }
                // Into the container below: one value, a key and value, or all down to the mark.
                b'a' | b'b' => {
                    let v = stack.pop()?;
                    container(&mut children, &stack)?.push(v)
                }
                b's' => {
                    let v = stack.pop()?;
                    let k = stack.pop()?;
                    container(&mut children, &stack)?.extend([k, v])
                }
                b'e' | b'u' | 0x90 => {
                    let items = above_mark(&mut stack, &mut marks)?;
                    container(&mut children, &stack)?.extend(items)
                }
                _ => return None,
            }
        }
    }

    /// (depth, values) of the top value, values saturating at `u64::MAX`. Iterative, each node
    /// measured once; a node met again while it is being measured (a recursive structure,
    /// which serde-pickle refuses) counts as a scalar.
    fn measure(&self) -> (usize, u64) {
        let n = self.children.len();
        let mut depth = vec![0usize; n];
        let mut values = vec![0u64; n];
        // 0: not seen, 1: in progress, 2: measured.
        let mut state = vec![0u8; n];
        let mut stack = vec![self.top];
        while let Some(&v) = stack.last() {
            let vi = v as usize;
            match state[vi] {
                0 => {
                    state[vi] = 1;
                    stack.extend(self.children[vi].iter().filter(|&&c| state[c as usize] == 0));
                }
                1 => {
                    stack.pop();
                    let (mut d, mut s) = (0usize, 1u64);
                    for &c in &self.children[vi] {
                        let c = c as usize;
                        if state[c] == 2 {
                            d = d.max(depth[c]);
                            s = s.saturating_add(values[c]);
                        } else {
                            s = s.saturating_add(1);
                        }
                    }
                    depth[vi] = d + usize::from(vi != 0);
                    values[vi] = s;
                    state[vi] = 2;
                }
                _ => {
                    stack.pop();
                }
            }
        }
        (depth[self.top as usize], values[self.top as usize])
    }
}
