" Vim syntax file
" Language: dps scenarios (Dev-PSchema), see docs/language.md
" The keyword lists follow grammar/dps.pest.

if exists("b:current_syntax")
  finish
endif

syn keyword dpsImport use std
syn keyword dpsDeclaration grid property body object sensor action rule agent experiment hardware stage
syn keyword dpsRule on when set remove emit top no at for where in each cell noise add reset until goal run after most
syn keyword dpsOperatorWord and or not
syn keyword dpsAgent weights excitation model adapt per decay grow toward chain limit motor program successes tolerance bootstrap expect
syn keyword dpsHardware port commands status sensors success failure pending timeout home perceive read send sends observe as from
syn keyword dpsType symbol bool position int float column row
syn keyword dpsBoolean true false
syn match dpsHeader "^\s*dps\s\+[0-9.]\+"
syn match dpsGrid "\<[0-9]\+\s*x\s*[0-9]\+\>"
syn match dpsNumber "-\=\<[0-9]\+\(\.[0-9]\+\)\=\([eE][+-]\=[0-9]\+\)\=\>%\="
syn match dpsDuration "\<[0-9]\+\(\.[0-9]\+\)\=s\>"
syn match dpsOperator "=>\|==\|!=\|<=\|>=\|\.\.\|::"
syn region dpsHole start="{" end="}" contained contains=dpsNumber,dpsOperator
syn region dpsString start=+"+ skip=+\\.+ end=+"+ contains=dpsHole
syn match dpsLineComment "//.*$" contains=@Spell
syn region dpsBlockComment start="/\*" end="\*/" contains=@Spell

hi def link dpsImport Include
hi def link dpsDeclaration Keyword
hi def link dpsRule Statement
hi def link dpsOperatorWord Operator
hi def link dpsAgent Keyword
hi def link dpsHardware Keyword
hi def link dpsType Type
hi def link dpsBoolean Boolean
hi def link dpsHeader PreProc
hi def link dpsGrid Number
hi def link dpsNumber Number
hi def link dpsDuration Number
hi def link dpsOperator Operator
hi def link dpsHole Special
hi def link dpsString String
hi def link dpsLineComment Comment
hi def link dpsBlockComment Comment

let b:current_syntax = "dps"
