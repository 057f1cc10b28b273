(* FHGPC_FB: the fuzzy Hammerstein GPC of libfhgpc as an IEC 61131-3
   function block, the way CODESYS-style external libraries wrap a C
   library: the C calls are declared as external functions (implemented by
   the runtime component that links libfhgpc.a), the block owns one
   controller handle and follows the PLCopen Enable/Valid/Busy/Error/ErrorID
   convention. plc/README.md documents the ErrorID mapping and the
   runtime-side glue. The STRUCT types mirror include/fhgpc.h field for
   field (scripts/check-plc compares them). *)

TYPE FHGPC_CONFIG :
STRUCT
    struct_size : UDINT;       (* SIZEOF(FHGPC_CONFIG) *)
    sample_time : LREAL;
    n_sets : UDINT;
    u_min : LREAL;
    u_max : LREAL;
    du_max : LREAL;
    na : UDINT;
    nb : UDINT;
    nd : UDINT;
    nd_max : UDINT;
    forgetting : LREAL;
    p0 : LREAL;
    hp : UDINT;
    hc : UDINT;
    lambda : LREAL;
    dv_max : LREAL;
    y_min : LREAL;
    y_max : LREAL;
    xi : LREAL;
    ref_filter_pole : LREAL;
    backlash : LREAL;
    u_init : LREAL;
END_STRUCT
END_TYPE

TYPE FHGPC_STEP_INPUT :
STRUCT
    struct_size : UDINT;       (* SIZEOF(FHGPC_STEP_INPUT) *)
    setpoint : LREAL;
    y : LREAL;
    y_quality : UDINT;         (* 0 GOOD, 1 UNCERTAIN, 2 BAD *)
    mode : UDINT;              (* 0 AUTO, 1 MANUAL, 2 TRACK *)
    u_applied : LREAL;         (* NaN: as commanded *)
END_STRUCT
END_TYPE

TYPE FHGPC_STEP_OUTPUT :
STRUCT
    struct_size : UDINT;       (* SIZEOF(FHGPC_STEP_OUTPUT) *)
    u : LREAL;
    fallback_level : UDINT;
    flags : UDINT;             (* FHGPC_FLAG_* bits *)
END_STRUCT
END_TYPE

(* The C calls, external implementations resolved by the runtime (names in
   lower case, as CODESYS resolves them). Each returns the FhgpcStatus. *)
{attribute 'external_name' := 'fhgpc_abi_version'}
FUNCTION FHGPC_ABI_VERSION : UDINT
END_FUNCTION

{attribute 'external_name' := 'fhgpc_config_default'}
FUNCTION FHGPC_CONFIG_DEFAULT : DINT
VAR_INPUT
    pCfg : POINTER TO FHGPC_CONFIG;
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_new'}
FUNCTION FHGPC_CONTROLLER_NEW : DINT
VAR_INPUT
    pCfg : POINTER TO FHGPC_CONFIG;
    pHandle : POINTER TO POINTER TO BYTE;  (* out: FhgpcController* *)
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_load'}
FUNCTION FHGPC_CONTROLLER_LOAD : DINT
VAR_INPUT
    pBuf : POINTER TO BYTE;
    len : __UXINT;                          (* size_t *)
    pHandle : POINTER TO POINTER TO BYTE;
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_step_ex'}
FUNCTION FHGPC_CONTROLLER_STEP_EX : DINT
VAR_INPUT
    hCtrl : POINTER TO BYTE;
    pIn : POINTER TO FHGPC_STEP_INPUT;
    pOut : POINTER TO FHGPC_STEP_OUTPUT;
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_save'}
FUNCTION FHGPC_CONTROLLER_SAVE : DINT
VAR_INPUT
    hCtrl : POINTER TO BYTE;
    pBuf : POINTER TO BYTE;
    len : __UXINT;
    pWritten : POINTER TO __UXINT;
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_retune'}
FUNCTION FHGPC_CONTROLLER_RETUNE : DINT
VAR_INPUT
    hCtrl : POINTER TO BYTE;
    pCfg : POINTER TO FHGPC_CONFIG;
    pTuning : POINTER TO BYTE;              (* 0: keep the running tuning *)
END_VAR
END_FUNCTION

{attribute 'external_name' := 'fhgpc_controller_free'}
FUNCTION FHGPC_CONTROLLER_FREE : DINT
VAR_INPUT
    hCtrl : POINTER TO BYTE;
END_VAR
END_FUNCTION

(* One controller instance, called once per task cycle.

   Rising Enable: a controller from the retain image (RetainLen > 0 and it
   loads), else a new one from Config. While enabled: one step_ex per call;
   every SaveEvery calls the state is written to the retain area; a rising
   Retune applies Config to the running controller (limits and tuning; what
   needs a new model is refused and the running settings stay). Falling
   Enable frees the controller and clears the outputs.

   Valid: Output is a command the actuator may take. Error: the block holds
   no usable controller (ErrorID says why; a falling and rising Enable
   starts again). Warning: the block runs, the last call reported something
   (WarningID, same codes). *)
FUNCTION_BLOCK FHGPC_FB
VAR_INPUT
    Enable : BOOL;
    Setpoint : LREAL;
    PV : LREAL;                   (* the measurement y(k) *)
    PVQuality : UDINT := 0;       (* 0 GOOD, 1 UNCERTAIN, 2 BAD *)
    Mode : UDINT := 0;            (* 0 AUTO, 1 MANUAL, 2 TRACK *)
    ManualOutput : LREAL;         (* the applied input outside AUTO *)
    Config : FHGPC_CONFIG;        (* struct_size set by the block *)
    Retune : BOOL;                (* rising edge: apply Config *)
    SaveEvery : UDINT := 100;     (* calls between retain writes; 0 = never *)
END_VAR
VAR_IN_OUT
    Retain : ARRAY [0..16383] OF BYTE;  (* in a RETAIN/PERSISTENT area *)
    RetainLen : __UXINT;                (* bytes of the image; 0 = none *)
END_VAR
VAR_OUTPUT
    Valid : BOOL;
    Busy : BOOL;
    Error : BOOL;
    ErrorID : WORD;
    Warning : BOOL;
    WarningID : WORD;
    Output : LREAL;               (* u(k), to hold until the next call *)
    Flags : DWORD;                (* FHGPC_FLAG_* of the last step *)
    FallbackLevel : UDINT;        (* 3: the controller asks for MANUAL *)
END_VAR
VAR
    hCtrl : POINTER TO BYTE;
    enablePrev : BOOL;
    retunePrev : BOOL;
    sinceSave : UDINT;
    stepIn : FHGPC_STEP_INPUT;
    stepOut : FHGPC_STEP_OUTPUT;
    written : __UXINT;
    status : DINT;
    nanBits : LWORD := 16#7FF8000000000000;  (* a quiet NaN *)
    pNan : POINTER TO LREAL;
END_VAR
VAR CONSTANT
    (* ErrorID/WarningID: the FhgpcStatus codes 1..8 of ABI version 1
       unchanged, then the block's own codes from 16#0100. *)
    ERR_NONE : WORD := 16#0000;
    ERR_ABI_VERSION : WORD := 16#0100;   (* library is not ABI version 1 *)
    ERR_RETAIN_REJECTED : WORD := 16#0101; (* warning: started fresh *)
    ERR_MANUAL_REQUESTED : WORD := 16#0102; (* warning: fallback level 3 *)
END_VAR

IF Enable AND NOT enablePrev THEN
    Error := FALSE; ErrorID := ERR_NONE;
    Warning := FALSE; WarningID := ERR_NONE;
    sinceSave := 0;
    hCtrl := 0;
    IF FHGPC_ABI_VERSION() <> 1 THEN
        Error := TRUE; ErrorID := ERR_ABI_VERSION;
    ELSE
        IF RetainLen > 0 THEN
            status := FHGPC_CONTROLLER_LOAD(ADR(Retain), RetainLen, ADR(hCtrl));
            IF status <> 0 THEN
                hCtrl := 0;
                Warning := TRUE; WarningID := ERR_RETAIN_REJECTED;
            END_IF
        END_IF
        IF hCtrl = 0 THEN
            Config.struct_size := SIZEOF(Config);
            status := FHGPC_CONTROLLER_NEW(ADR(Config), ADR(hCtrl));
            IF status <> 0 THEN
                hCtrl := 0;
                Error := TRUE; ErrorID := DINT_TO_WORD(status);
            END_IF
        END_IF
    END_IF
ELSIF NOT Enable AND enablePrev THEN
    IF hCtrl <> 0 THEN
        FHGPC_CONTROLLER_FREE(hCtrl);
        hCtrl := 0;
    END_IF
    Error := FALSE; ErrorID := ERR_NONE;
    Warning := FALSE; WarningID := ERR_NONE;
END_IF
enablePrev := Enable;

IF Enable AND hCtrl <> 0 THEN
    Warning := FALSE; WarningID := ERR_NONE;
    IF Retune AND NOT retunePrev THEN
        Config.struct_size := SIZEOF(Config);
        status := FHGPC_CONTROLLER_RETUNE(hCtrl, ADR(Config), 0);
        IF status <> 0 THEN
            Warning := TRUE; WarningID := DINT_TO_WORD(status);
        END_IF
    END_IF

    stepIn.struct_size := SIZEOF(stepIn);
    stepIn.setpoint := Setpoint;
    stepIn.y := PV;
    stepIn.y_quality := PVQuality;
    stepIn.mode := Mode;
    IF Mode = 0 THEN
        pNan := ADR(nanBits);              (* the bits, not a conversion *)
        stepIn.u_applied := pNan^;         (* NaN: as commanded *)
    ELSE
        stepIn.u_applied := ManualOutput;
    END_IF
    stepOut.struct_size := SIZEOF(stepOut);
    status := FHGPC_CONTROLLER_STEP_EX(hCtrl, ADR(stepIn), ADR(stepOut));
    CASE status OF
    0:      (* OK *)
        ;
    3, 4, 5, 7:  (* INVALID_INPUT, NUMERICAL, INFEASIBLE, TIME_LIMIT: the
                    output is the held or fallback command, within limits *)
        Warning := TRUE; WarningID := DINT_TO_WORD(status);
    ELSE    (* NULL_POINTER, INTERNAL (handle poisoned), unknown *)
        Error := TRUE; ErrorID := DINT_TO_WORD(status);
        FHGPC_CONTROLLER_FREE(hCtrl);
        hCtrl := 0;
    END_CASE
    IF hCtrl <> 0 THEN
        Output := stepOut.u;
        Flags := UDINT_TO_DWORD(stepOut.flags);
        FallbackLevel := stepOut.fallback_level;
        IF FallbackLevel = 3 AND NOT Warning THEN
            Warning := TRUE; WarningID := ERR_MANUAL_REQUESTED;
        END_IF
        sinceSave := sinceSave + 1;
        IF SaveEvery > 0 AND sinceSave >= SaveEvery THEN
            sinceSave := 0;
            status := FHGPC_CONTROLLER_SAVE(hCtrl, ADR(Retain), SIZEOF(Retain), ADR(written));
            IF status = 0 THEN
                RetainLen := written;
            ELSIF NOT Warning THEN
                Warning := TRUE; WarningID := DINT_TO_WORD(status);
            END_IF
        END_IF
    END_IF
END_IF
retunePrev := Retune;

Busy := Enable AND hCtrl <> 0;
Valid := Busy AND NOT Error;
IF NOT Valid THEN
    Flags := 0;
    FallbackLevel := 0;
END_IF
END_FUNCTION_BLOCK
