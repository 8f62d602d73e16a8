//! Machine code for a [`Tape`], by Cranelift: straight-line code over the inputs, the
//! elementary functions called in Rust's f64 (so that they round as the f64 evaluation does),
//! the guards folded into one flag that the function returns.

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, MemFlagsData, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};

use super::trace::{Func, Op, Operand, Tape};
use crate::real::Cmp;

/// Why a tape could not be compiled (the host is not supported, or Cranelift refused it).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("code generation failed: {0}")]
pub struct CompileError(String);

fn failed(e: impl std::fmt::Display) -> CompileError {
    CompileError(e.to_string())
}

type Entry = unsafe extern "C" fn(*const f64, *const f64, *mut f64, *mut f64) -> u8;

/// A tape compiled to machine code.
pub struct Compiled {
    /// Owns the code `entry` points into: freed when `self` is dropped, never before.
    module: Option<JITModule>,
    entry: Entry,
    states: usize,
    parameters: usize,
    outputs: [usize; 2],
}

impl std::fmt::Debug for Compiled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Compiled")
            .field("states", &self.states)
            .field("parameters", &self.parameters)
            .field("outputs", &self.outputs)
            .finish()
    }
}

impl Drop for Compiled {
    fn drop(&mut self) {
        if let Some(module) = self.module.take() {
            // SAFETY: the code is called only through `self.entry`, by `eval`, which cannot
            // run while `self` is being dropped; nothing else holds a pointer into it.
            unsafe { module.free_memory() }
        }
    }
}

impl Compiled {
    /// Evaluates the tape at (`states`, `parameters`) into its two lists of outputs; false
    /// when a guard fails, that is when the point would have taken another branch than the
    /// traced one (the outputs are then not those of the function).
    ///
    /// # Panics
    /// When the slices are not as long as the tape's inputs and outputs.
    #[inline]
    pub fn eval(
        &self,
        states: &[f64],
        parameters: &[f64],
        first: &mut [f64],
        second: &mut [f64],
    ) -> bool {
        assert!(
            states.len() == self.states
                && parameters.len() == self.parameters
                && first.len() == self.outputs[0]
                && second.len() == self.outputs[1]
        );
        // SAFETY: the code was generated from a tape of these numbers of states, parameters
        // and outputs: it reads states[..self.states] and parameters[..self.parameters] and
        // writes first[..self.outputs[0]] and second[..self.outputs[1]] only, all checked
        // above, calls only the functions of `CALLED_AT` and `ld_powi` and keeps no
        // pointer. The module that owns the code lives in `self`.
        let (x, p) = (states.as_ptr(), parameters.as_ptr());
        unsafe { (self.entry)(x, p, first.as_mut_ptr(), second.as_mut_ptr()) != 0 }
    }
}

/// The elementary functions the code calls (Sqrt and Abs are instructions), each through
/// [`called`] at its index.
const CALLED: [Func; 6] = [
    Func::Exp,
    Func::Ln,
    Func::Atan,
    Func::Tanh,
    Func::Sin,
    Func::Cos,
];

/// `CALLED[K]` in Rust's f64 ([`Func::apply`], as the trace computed it), for the code to call.
extern "C" fn called<const K: usize>(x: f64) -> f64 {
    CALLED[K].apply(x)
}

/// The address of [`called`] for each function of [`CALLED`].
const CALLED_AT: [*const u8; 6] = [
    called::<0> as *const u8,
    called::<1> as *const u8,
    called::<2> as *const u8,
    called::<3> as *const u8,
    called::<4> as *const u8,
    called::<5> as *const u8,
];

extern "C" fn ld_powi(x: f64, n: i32) -> f64 {
    x.powi(n)
}

fn float_cc(cmp: Cmp) -> FloatCC {
    match cmp {
        Cmp::Gt => FloatCC::GreaterThan,
        Cmp::Ge => FloatCC::GreaterThanOrEqual,
        Cmp::Lt => FloatCC::LessThan,
        Cmp::Le => FloatCC::LessThanOrEqual,
        Cmp::Eq => FloatCC::Equal,
    }
}

/// Compiles `tape` for this machine.
pub fn compile(tape: &Tape) -> Result<Compiled, CompileError> {
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").map_err(failed)?;
    flags
        .set("use_colocated_libcalls", "false")
        .map_err(failed)?;
    flags.set("is_pic", "false").map_err(failed)?;
    let isa = cranelift_native::builder()
        .map_err(failed)?
        .finish(settings::Flags::new(flags))
        .map_err(failed)?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    let name = |f: Func| format!("ld_{f:?}");
    for (&f, &at) in CALLED.iter().zip(&CALLED_AT) {
        builder.symbol(name(f), at);
    }
    builder.symbol("ld_powi", ld_powi as *const u8);
    let mut module = JITModule::new(builder);
    let pointer = module.target_config().pointer_type();

    let mut unary = module.make_signature();
    unary.params.push(AbiParam::new(types::F64));
    unary.returns.push(AbiParam::new(types::F64));
    let mut powi = module.make_signature();
    powi.params.push(AbiParam::new(types::F64));
    powi.params.push(AbiParam::new(types::I32));
    powi.returns.push(AbiParam::new(types::F64));
    let mut imported = Vec::new();
    for &f in &CALLED {
        imported.push(
            module
                .declare_function(&name(f), Linkage::Import, &unary)
                .map_err(failed)?,
        );
    }
    let powi_id = module
        .declare_function("ld_powi", Linkage::Import, &powi)
        .map_err(failed)?;

    let mut ctx = module.make_context();
    for _ in 0..4 {
        ctx.func.signature.params.push(AbiParam::new(pointer));
    }
    ctx.func.signature.returns.push(AbiParam::new(types::I8));
    let entry_id = module
        .declare_function("rhs", Linkage::Export, &ctx.func.signature)
        .map_err(failed)?;

    let mut fctx = FunctionBuilderContext::new();
    {
        let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
        let block = b.create_block();
        b.append_block_params_for_function_params(block);
        b.switch_to_block(block);
        let params = b.block_params(block);
        let (states, parameters) = (params[0], params[1]);
        let (first, second) = (params[2], params[3]);
        let split = tape.states as u32;
        let refs: Vec<_> = imported
            .iter()
            .map(|&id| module.declare_func_in_func(id, b.func))
            .collect();
        let powi_ref = module.declare_func_in_func(powi_id, b.func);
        let flags = MemFlagsData::trusted();
        let mut nodes: Vec<Value> = Vec::with_capacity(tape.ops.len());
        let value = |b: &mut FunctionBuilder, nodes: &[Value], o: Operand| match o {
            Operand::Node(k) => nodes[k as usize],
            Operand::Const(c) => b.ins().f64const(c),
        };
        for op in &tape.ops {
            let v = match *op {
                Op::Input(k) if k < split => b.ins().load(types::F64, flags, states, 8 * k as i32),
                Op::Input(k) => b
                    .ins()
                    .load(types::F64, flags, parameters, 8 * (k - split) as i32),
                Op::Add(x, y) => {
                    let (x, y) = (value(&mut b, &nodes, x), value(&mut b, &nodes, y));
                    b.ins().fadd(x, y)
                }
                Op::Sub(x, y) => {
                    let (x, y) = (value(&mut b, &nodes, x), value(&mut b, &nodes, y));
                    b.ins().fsub(x, y)
                }
                Op::Mul(x, y) => {
                    let (x, y) = (value(&mut b, &nodes, x), value(&mut b, &nodes, y));
                    b.ins().fmul(x, y)
                }
                Op::Div(x, y) => {
                    let (x, y) = (value(&mut b, &nodes, x), value(&mut b, &nodes, y));
                    b.ins().fdiv(x, y)
                }
                Op::Neg(x) => {
                    let x = value(&mut b, &nodes, x);
                    b.ins().fneg(x)
                }
                Op::Unary(f, x) => {
                    let x = value(&mut b, &nodes, x);
                    match f {
                        Func::Sqrt => b.ins().sqrt(x),
                        Func::Abs => b.ins().fabs(x),
                        _ => {
                            let k = CALLED.iter().position(|&g| g == f);
                            let r = refs[k.expect("every other function is called")];
                            let c = b.ins().call(r, &[x]);
                            b.inst_results(c)[0]
                        }
                    }
                }
                Op::Powi(x, n) => {
                    let x = value(&mut b, &nodes, x);
                    let n = b.ins().iconst(types::I32, i64::from(n));
                    let c = b.ins().call(powi_ref, &[x, n]);
                    b.inst_results(c)[0]
                }
                Op::Select {
                    cmp,
                    a,
                    b: other,
                    then,
                    otherwise,
                } => {
                    let (x, y) = (value(&mut b, &nodes, a), value(&mut b, &nodes, other));
                    let (t, e) = (
                        value(&mut b, &nodes, then),
                        value(&mut b, &nodes, otherwise),
                    );
                    let c = b.ins().fcmp(float_cc(cmp), x, y);
                    b.ins().select(c, t, e)
                }
            };
            nodes.push(v);
        }
        for (k, &o) in tape.outputs.iter().enumerate() {
            let v = value(&mut b, &nodes, o);
            let (to, at) = match k < tape.first_outputs {
                true => (first, k),
                false => (second, k - tape.first_outputs),
            };
            b.ins().store(flags, v, to, 8 * at as i32);
        }
        let mut ok = b.ins().iconst(types::I8, 1);
        for g in &tape.guards {
            let (x, y) = (value(&mut b, &nodes, g.a), value(&mut b, &nodes, g.b));
            let mut c = b.ins().fcmp(float_cc(g.cmp), x, y);
            if !g.holds {
                c = b.ins().bxor_imm_u(c, 1);
            }
            ok = b.ins().band(ok, c);
        }
        b.ins().return_(&[ok]);
        b.seal_all_blocks();
        b.finalize(module.target_config());
    }
    module.define_function(entry_id, &mut ctx).map_err(failed)?;
    module.clear_context(&mut ctx);
    module.finalize_definitions().map_err(failed)?;
    let code = module.get_finalized_function(entry_id);
    // SAFETY: `code` is the function just defined with the signature of `Entry`
    // (two pointers in, one byte out, the platform's C calling convention).
    let entry = unsafe { std::mem::transmute::<*const u8, Entry>(code) };
    Ok(Compiled {
        module: Some(module),
        entry,
        states: tape.states,
        parameters: tape.parameters,
        outputs: [tape.first_outputs, tape.outputs.len() - tape.first_outputs],
    })
}
