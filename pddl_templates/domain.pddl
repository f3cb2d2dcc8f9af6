;; Domain skeleton. The learned model is filled into the placeholders in braces:
;; the domain name, the type hierarchy, the predicates and the action schemas.
;; Several lines filled into a placeholder are indented like the placeholder's line.
;; Keep the parentheses balanced.
(define (domain {domain_name})
  (:requirements :strips :typing)
  (:types
    {types})
  (:predicates
    {predicates})
  {actions})
